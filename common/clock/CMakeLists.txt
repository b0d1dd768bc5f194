# Clock offset between hosts, NTP-style (no DDS): the t1..t4 maths, a per-host estimator, the
# offset timeline that puts one host's timestamps on the reference clock, and a wall clock that
# tests can shift.
add_library(ceac_clock STATIC clock_offset.cpp)
ceac_target_headers(ceac_clock clock ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_clock PUBLIC ceac_util)
