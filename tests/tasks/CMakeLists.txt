# Task server: geometry / logic (pure), the NatNet parser and UDP source, the service over DDS.
ceac_add_unit_test(test_tasks_geometry SOURCES test_geometry.cpp LIBS ceac_tasks ceac_test_support)
ceac_add_unit_test(test_tasks_feedback SOURCES test_feedback.cpp LIBS ceac_tasks ceac_test_support)
ceac_add_unit_test(test_tasks_display SOURCES test_display.cpp
                   LIBS ceac_tasks_render ceac_tasks_sdl ceac_test_support)
ceac_add_unit_test(test_tasks_recorder SOURCES test_recorder.cpp
                   LIBS ceac_tasks_render ceac_test_support)
ceac_add_unit_test(test_task_msg SOURCES test_task_msg.cpp LIBS ceac_task_msg)
ceac_add_unit_test(test_tasks_natnet SOURCES test_natnet.cpp LIBS ceac_hw_mocap ceac_test_support)
ceac_add_dds_test(test_task_service DOMAIN 40 TIMEOUT 120 SOURCES test_task_service.cpp
                  LIBS ceac_dds ceac_tasks ceac_test_support)
add_dependencies(test_task_service ceac-task ceac)
# Issue 18 helper domains 150..159.
ceac_add_dds_test(test_task_calibrate DOMAIN 150 TIMEOUT 90 SOURCES test_task_calibrate.cpp
                  LIBS ceac_dds ceac_tasks ceac_test_support)
add_dependencies(test_task_calibrate ceac-task)

# Latency probe for docs/tasks.md (run by hand against a running ceac-task; not a test).
add_executable(task_latency_probe task_latency_probe.cpp)
target_link_libraries(task_latency_probe PRIVATE ceac_dds ceac_tasks)
target_compile_definitions(task_latency_probe PRIVATE CEAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(task_latency_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
