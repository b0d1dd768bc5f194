# The controller node in-process: fake elbow, fake clock, no DDS.
ceac_add_unit_test(test_controller_node GATE SOURCES test_controller_node.cpp
                   LIBS ceac_controller_node ceac_test_support)
# The real executable's --stop-motor (no DDS: it exits before creating a participant).
ceac_add_unit_test(test_stop_motor NATIVE_ONLY SOURCES test_stop_motor.cpp LIBS ceac_test_support)
add_dependencies(test_stop_motor ceac-controller)
# Two real controllers on one domain (domain 230), unsecured and secured: the younger holds its
# motor stopped.
ceac_add_dds_test(test_duplicate_controller DOMAIN 230 TIMEOUT 180 SOURCES test_duplicate_controller.cpp
                  LIBS ceac_dds ceac_security ceac_test_support)
add_dependencies(test_duplicate_controller ceac-controller)
