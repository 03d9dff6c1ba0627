# bench/minkowski: the driver of run.sh (the union-of-balls geometry timed against N).
add_executable(bench_minkowski bench_minkowski.cpp)
target_link_libraries(bench_minkowski PRIVATE modmd_minkowski_geometry)
