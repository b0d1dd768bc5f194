# The elbow interface and its simulated E-TWO backend.
add_library(ceac_hw_elbow STATIC sim_elbow.cpp elbow_supervisor.cpp)
target_include_directories(ceac_hw_elbow PUBLIC ${CMAKE_SOURCE_DIR}/hw)
target_link_libraries(ceac_hw_elbow PUBLIC ceac_control ceac_util)
