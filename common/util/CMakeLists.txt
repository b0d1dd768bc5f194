# Clocks, logging, YAML config helpers, CSV reading with file:line:column errors.
add_library(ceac_util STATIC logging.cpp config.cpp csv.cpp process_group.cpp)
target_include_directories(ceac_util PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(ceac_util PUBLIC spdlog::spdlog yaml-cpp Threads::Threads)
