add_executable(ceac-controller main.cpp)
target_link_libraries(ceac-controller PRIVATE ceac_control ceac_hw_elbow ceac_hw_roboclaw ceac_hw_pwm ceac_dds ceac_util CLI11::CLI11)
