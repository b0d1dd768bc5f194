# The control law of the paper. Pure: no DDS, no hardware, no I/O.
add_library(ceac_control STATIC trunk_controller.cpp control_loop.cpp)
target_include_directories(ceac_control PUBLIC ${CMAKE_SOURCE_DIR}/common)
