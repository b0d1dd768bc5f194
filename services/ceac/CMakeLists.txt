# `ceac`: the single command-line program; one file per subcommand, registered in main.cpp.
add_executable(ceac main.cpp replay_command.cpp)
target_include_directories(ceac PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac PRIVATE ceac_replay ceac_util CLI11::CLI11)
