# ceac-sim: the simulated participant in real time (DDS + tracker UDP front-end over experiment/sim).
add_executable(ceac-sim main.cpp)
target_compile_definitions(ceac-sim PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(ceac-sim PRIVATE ceac_sim ceac_task_msg ceac_tasks ceac_dds ceac_util CLI11::CLI11)
