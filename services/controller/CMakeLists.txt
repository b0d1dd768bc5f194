# The controller node: every rule of the controller service, with no DDS (unit-tested in
# tests/controller/). The executable is the DDS wiring around it.
add_library(ceac_controller_node STATIC controller_node.cpp controller_config.cpp realtime.cpp)
target_include_directories(ceac_controller_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_controller_node PUBLIC ceac_control ceac_hw_elbow ceac_hw_roboclaw
                                                  ceac_hw_pwm ceac_util)

add_executable(ceac-controller main.cpp)
target_link_libraries(ceac-controller PRIVATE ceac_controller_node ceac_contracts ceac_dds ceac_util
                                              CLI11::CLI11)
