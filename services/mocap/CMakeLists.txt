# ceac-mocap: motion capture (NatNet / CSV replay) -> ceac/mocap/frame. Logic without DDS in
# ceac_mocap_bridge (tested directly), the DDS front-end in main.cpp.
add_library(ceac_mocap_bridge STATIC bridge.cpp mocap_config.cpp)
target_include_directories(ceac_mocap_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_mocap_bridge PUBLIC ceac_hw_mocap ceac_tasks ceac_util Eigen3::Eigen)

add_executable(ceac-mocap main.cpp)
target_link_libraries(ceac-mocap PRIVATE ceac_mocap_bridge ceac_dds ceac_util CLI11::CLI11)
