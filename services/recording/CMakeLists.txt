# The DDS-typed side of the recording, kept out of experiment/ (which has no DDS types):
# ceac_recording_codec  CDR (de)serialization of every topic of common/dds/topics.hpp
# ceac_recording_export the export of a recorded session to the analysis' trial format
# ceac_recording_dds    `ceac play`: republishing a recording over DDS
# Headers keep the "recording/..." include prefix.
add_library(ceac_recording_codec INTERFACE)
ceac_target_headers(ceac_recording_codec recording ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_recording_codec INTERFACE ceac_dds ceac_msgs fastrtps fastcdr)

add_library(ceac_recording_export STATIC export.cpp clock_correction.cpp)
target_link_libraries(ceac_recording_export PUBLIC ceac_recording ceac_recording_codec ceac_clock
                                            PRIVATE ceac_contracts nlohmann_json::nlohmann_json)

add_library(ceac_recording_dds STATIC player.cpp)
target_link_libraries(ceac_recording_dds PUBLIC ceac_recording ceac_recording_codec ceac_dds)
