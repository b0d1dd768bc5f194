# Motion-capture input: the source interface, CSV replay, OptiTrack NatNet over UDP (no DDS).
add_library(ceac_hw_mocap STATIC csv_replay.cpp natnet.cpp natnet_client.cpp natnet_source.cpp
                                 udp_receiver.cpp)
ceac_target_headers(ceac_hw_mocap mocap ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_hw_mocap PUBLIC ceac_util Eigen3::Eigen)
