# The controller node in-process: fake elbow, fake clock, no DDS.
ceac_add_unit_test(test_controller_node SOURCES test_controller_node.cpp
                   LIBS ceac_controller_node ceac_test_support)
