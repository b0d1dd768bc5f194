add_executable(ceac-clock main.cpp)
target_link_libraries(ceac-clock PRIVATE ceac_dds ceac_clock ceac_util CLI11::CLI11)
