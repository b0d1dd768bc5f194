# The study protocol (YAML -> ordered trials) and the session directory: pure, no DDS.
add_library(ceac_protocol STATIC protocol.cpp session_store.cpp session_runner.cpp tlx.cpp
                          workload.cpp)
ceac_target_headers(ceac_protocol protocol ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ceac_protocol PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(ceac_protocol PUBLIC ceac_contracts ceac_tasks ceac_util yaml-cpp
                                           nlohmann_json::nlohmann_json)
