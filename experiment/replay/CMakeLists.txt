# Offline replay of a trunk recording through the control core (`ceac replay`).
add_library(ceac_replay STATIC replay.cpp)
target_include_directories(ceac_replay PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_replay PUBLIC ceac_control ceac_kinematics ceac_util)
