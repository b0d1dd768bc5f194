# The recording store (SQLite, one database per session) and the logger's queue + writer thread:
# study logic without DDS types (the payloads are opaque bytes here). What decodes them - the CDR
# codec, the export to the analysis' trial format and `ceac play` - is services/recording.
find_package(SQLite3 REQUIRED)
add_library(ceac_recording STATIC store.cpp recorder.cpp)
target_include_directories(ceac_recording PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_recording PUBLIC SQLite::SQLite3 Threads::Threads)
