# Whole-system physics of the LJ liquid (lennard-jones, cell-list, velocity-verlet and the core's
# threads together): energy conservation in NVE, and forces, neighbour lists and trajectories
# with 1, 2 and 3 threads against each other and against an independent pair sum.
add_executable(test_nve test_nve.cpp)
target_link_libraries(test_nve PRIVATE modmd_test_main)
add_test(NAME physics.nve-energy COMMAND test_nve)
set_tests_properties(physics.nve-energy PROPERTIES TIMEOUT 600)

add_executable(test_threads test_threads.cpp)
target_link_libraries(test_threads PRIVATE modmd_test_main)
add_test(NAME physics.threads COMMAND test_threads)
# the same with the portable builds (the pair layer's SSE2 build, the cell list's portable kernels)
add_test(NAME physics.threads.portable COMMAND test_threads)
set_tests_properties(physics.threads.portable PROPERTIES ENVIRONMENT "MODMD_NO_AVX512=1;MODMD_SIMD=portable")
