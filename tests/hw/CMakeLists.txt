# Real-hardware elbow backends against their fakes (pseudo-terminal RoboClaw, temporary sysfs).
ceac_add_unit_test(test_hw_roboclaw GATE SOURCES test_roboclaw.cpp LIBS ceac_hw_roboclaw ceac_test_support)
ceac_add_unit_test(test_hw_pwm GATE SOURCES test_pwm.cpp LIBS ceac_hw_pwm ceac_test_support)
if(TARGET ceac)
  # `ceac elbow calibrate | home`, the executable against the fake drive.
  ceac_add_unit_test(test_hw_elbow_cli SOURCES test_elbow_cli.cpp LIBS ceac_hw_roboclaw ceac_test_support)
  add_dependencies(test_hw_elbow_cli ceac)
endif()
