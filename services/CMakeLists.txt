add_subdirectory(ceac)
