# Offline replay of a trunk recording through the control core (`ceac replay`).
add_library(ceac_replay STATIC replay.cpp)
ceac_target_headers(ceac_replay replay ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_replay PUBLIC ceac_control ceac_kinematics ceac_util)
