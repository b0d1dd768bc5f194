# Motion-capture input: the source interface, CSV replay, OptiTrack NatNet over UDP (no DDS).
add_library(ceac_hw_mocap STATIC csv_replay.cpp natnet.cpp natnet_client.cpp natnet_source.cpp
                                 udp_receiver.cpp)
target_include_directories(ceac_hw_mocap PUBLIC ${CMAKE_SOURCE_DIR}/hw ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_hw_mocap PUBLIC ceac_util Eigen3::Eigen)
