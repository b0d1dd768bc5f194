# ceac-logger: every topic into one SQLite database per session (docs/recording.md).
add_executable(ceac-logger main.cpp)
target_link_libraries(ceac-logger PRIVATE ceac_recording ceac_recording_codec ceac_dds ceac_util CLI11::CLI11)
add_dependencies(ceac-logger ceac_build_info)
