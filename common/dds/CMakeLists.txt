# DDS helpers: participants from XML profiles or the built-in loopback set-up, the topic table
# with each topic's QoS, checked typed writers/readers, and the health heartbeat.
add_library(ceac_dds STATIC participant.cpp qos.cpp health.cpp monitor.cpp clock_probe.cpp)
ceac_target_headers(ceac_dds dds ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_dds PUBLIC ceac_msgs ceac_clock ceac_contracts ceac_util ceac_security fastrtps fastcdr nlohmann_json::nlohmann_json)
