add_executable(ceac-tracker main.cpp)
target_link_libraries(ceac-tracker PRIVATE ceac_hw_tracker ceac_kinematics ceac_dds ceac_util CLI11::CLI11)
