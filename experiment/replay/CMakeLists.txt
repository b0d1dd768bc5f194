# Offline replay of a trunk recording through the control core (`ceac replay`).
add_library(ceac_replay STATIC replay.cpp)
ceac_target_headers(ceac_replay replay ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_replay PUBLIC ceac_control ceac_kinematics ceac_util)
# `ceac whatif`: another law on an exported session, open loop and through the twin (issue 20).
add_library(ceac_whatif STATIC whatif.cpp)
ceac_target_headers(ceac_whatif replay ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_whatif PUBLIC ceac_control ceac_analysis ceac_report ceac_sim ceac_hw_elbow
                                         nlohmann_json::nlohmann_json)
