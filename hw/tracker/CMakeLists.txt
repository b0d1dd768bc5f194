# Trunk tracker input: the lab's UDP row format, CSV replay, simulated trunk motion, and the
# validation every pose passes before it becomes a trunk angle.
add_library(ceac_hw_tracker STATIC pose.cpp sources.cpp calibration_store.cpp)
target_include_directories(ceac_hw_tracker PUBLIC ${CMAKE_SOURCE_DIR}/hw)
target_link_libraries(ceac_hw_tracker PUBLIC ceac_util ceac_kinematics)
