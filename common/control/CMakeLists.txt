# The control law of the paper. Pure: no DDS, no hardware, no I/O.
add_library(ceac_control STATIC trunk_controller.cpp control_loop.cpp)
ceac_target_headers(ceac_control control ${CMAKE_CURRENT_SOURCE_DIR})
