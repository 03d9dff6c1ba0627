
add_subdirectory(granular)
add_subdirectory(minkowski)
