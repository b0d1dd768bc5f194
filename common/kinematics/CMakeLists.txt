# Trunk flexion from the tracker orientation. Pure (Eigen only).
add_library(ceac_kinematics STATIC trunk_angle.cpp)
ceac_target_headers(ceac_kinematics kinematics ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_kinematics PUBLIC Eigen3::Eigen)
