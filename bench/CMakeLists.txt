
add_subdirectory(granular)
