add_subdirectory(ceac)
add_subdirectory(tracker)
add_subdirectory(controller)
add_subdirectory(task)
