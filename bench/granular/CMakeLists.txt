# bench/granular: the runner of run.sh (a scene through Simulation<3>, timed after a warm-up).
add_executable(bench_granular bench_granular.cpp)
target_link_libraries(bench_granular PRIVATE modmd_core)
