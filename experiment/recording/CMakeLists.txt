# The recording store (SQLite, one database per session), the logger's queue + writer thread and
# the export to the analysis' trial format: no DDS participants (ceac_recording). `ceac play`'s
# republishing over DDS is the separate ceac_recording_dds.
find_package(SQLite3 REQUIRED)
add_library(ceac_recording STATIC store.cpp recorder.cpp export.cpp)
target_include_directories(ceac_recording PUBLIC ${CMAKE_SOURCE_DIR}/experiment
                                                 ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_recording PUBLIC ceac_contracts ceac_msgs fastcdr fastrtps SQLite::SQLite3 Threads::Threads
                                     PRIVATE nlohmann_json::nlohmann_json)

add_library(ceac_recording_dds STATIC player.cpp)
target_link_libraries(ceac_recording_dds PUBLIC ceac_recording ceac_dds)
