# Trunk tracker input: the lab's UDP row format, CSV replay, simulated trunk motion, and the
# validation every pose passes before it becomes a trunk angle.
add_library(ceac_hw_tracker STATIC pose.cpp sources.cpp calibration_store.cpp)
ceac_target_headers(ceac_hw_tracker tracker ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_hw_tracker PUBLIC ceac_util ceac_kinematics)
