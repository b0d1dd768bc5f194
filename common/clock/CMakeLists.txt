# Clock offset between hosts, NTP-style (no DDS): the t1..t4 maths, a per-host estimator, the
# offset timeline that puts one host's timestamps on the reference clock, and a wall clock that
# tests can shift.
add_library(ceac_clock STATIC clock_offset.cpp)
target_include_directories(ceac_clock PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_clock PUBLIC ceac_util)
