# The elbow interface and its simulated E-TWO backend.
add_library(ceac_hw_elbow STATIC sim_elbow.cpp elbow_supervisor.cpp)
ceac_target_headers(ceac_hw_elbow elbow ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_hw_elbow PUBLIC ceac_control ceac_util)
