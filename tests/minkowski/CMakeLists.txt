# Minkowski functionals of unions of balls: exact cases, Boolean model, plugin and CLI.
add_executable(test_minkowski_exact test_exact.cpp)
target_link_libraries(test_minkowski_exact PRIVATE modmd_test_main modmd_minkowski_geometry)
add_test(NAME minkowski.exact COMMAND test_minkowski_exact)
set_tests_properties(minkowski.exact PROPERTIES TIMEOUT 120)

# benchmark driver for bench/minkowski/run.sh
add_executable(bench_minkowski ${PROJECT_SOURCE_DIR}/bench/minkowski/bench_minkowski.cpp)
target_link_libraries(bench_minkowski PRIVATE modmd_minkowski_geometry)
