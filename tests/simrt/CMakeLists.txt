# ceac-sim in real time over DDS with the real services (domains 60-69).
set(CEAC_SIMRT_BINARIES ceac-sim ceac-tracker ceac-controller ceac-task)
ceac_add_dds_test(test_simrt_prosthesis DOMAIN 60 TIMEOUT 90 SOURCES test_simrt_prosthesis.cpp
                  LIBS ceac_contracts ceac_dds ceac_util ceac_test_support)
add_dependencies(test_simrt_prosthesis ${CEAC_SIMRT_BINARIES})
ceac_add_dds_test(test_simrt_natural DOMAIN 61 TIMEOUT 90 SOURCES test_simrt_natural.cpp
                  LIBS ceac_contracts ceac_dds ceac_util ceac_test_support)
add_dependencies(test_simrt_natural ceac-sim ceac-tracker ceac-task)
ceac_add_unit_test(test_simrt_live SOURCES test_live.cpp LIBS ceac_sim)
ceac_add_unit_test(test_sim_arms SOURCES test_arms.cpp LIBS ceac_sim)
