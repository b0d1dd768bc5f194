# RoboClaw packet serial backend of the elbow interface (UART, no other dependency).
add_library(ceac_hw_roboclaw STATIC serial_port.cpp roboclaw_client.cpp roboclaw_elbow.cpp
                                    elbow_calibration.cpp)
ceac_target_headers(ceac_hw_roboclaw roboclaw ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_hw_roboclaw PUBLIC ceac_hw_elbow ceac_util)
