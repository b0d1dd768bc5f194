# The recording store (SQLite, one database per session) and the logger's queue + writer thread:
# study logic without DDS types (the payloads are opaque bytes here). What decodes them - the CDR
# codec, the export to the analysis' trial format and `ceac play` - is services/recording.
find_package(SQLite3 REQUIRED)
add_library(ceac_recording STATIC store.cpp recorder.cpp gaps.cpp)
ceac_target_headers(ceac_recording recording ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_recording PUBLIC SQLite::SQLite3 Threads::Threads)
