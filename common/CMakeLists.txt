add_subdirectory(util)
add_subdirectory(control)
add_subdirectory(kinematics)
add_subdirectory(dds)
