# The simulated participant (issue 4).
ceac_add_unit_test(test_sim SOURCES test_sim.cpp LIBS ceac_sim ceac_analysis ceac_test_support)
