# Trunk flexion from the tracker orientation. Pure (Eigen only).
add_library(ceac_kinematics STATIC trunk_angle.cpp)
target_include_directories(ceac_kinematics PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_kinematics PUBLIC Eigen3::Eigen)
