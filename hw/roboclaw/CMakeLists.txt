# RoboClaw packet serial backend of the elbow interface (UART, no other dependency).
add_library(ceac_hw_roboclaw STATIC serial_port.cpp roboclaw_client.cpp roboclaw_elbow.cpp
                                    elbow_calibration.cpp)
target_include_directories(ceac_hw_roboclaw PUBLIC ${CMAKE_SOURCE_DIR}/hw)
target_link_libraries(ceac_hw_roboclaw PUBLIC ceac_util)
