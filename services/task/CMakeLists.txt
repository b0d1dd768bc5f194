# ceac-task: the drawing / reaching task server (DDS front-end over experiment/tasks).
add_library(ceac_task_config STATIC task_config.cpp)
target_include_directories(ceac_task_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(ceac_task_config PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(ceac_task_config PUBLIC ceac_tasks_render ceac_util)

# The one msg <-> tasks mapping of the service edge (ceac-task and ceac-sim).
add_library(ceac_task_msg STATIC task_msg.cpp)
target_include_directories(ceac_task_msg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_task_msg PUBLIC ceac_tasks ceac_msgs)

add_executable(ceac-task main.cpp)
target_link_libraries(ceac-task PRIVATE ceac_task_config ceac_task_msg ceac_tasks_render ceac_tasks_sdl ceac_dds ceac_util
                                        CLI11::CLI11)
