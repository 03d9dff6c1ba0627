# coordination: lattices with known coordination numbers and random polydisperse configurations
# against an independent all-pairs count.
add_executable(test_coordination test_coordination.cpp)
target_link_libraries(test_coordination PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_coordination modmd-plugin-coordination modmd-plugin-lattice modmd-plugin-radii
  modmd-plugin-random)
add_test(NAME granular.coordination COMMAND test_coordination)
set_tests_properties(granular.coordination PROPERTIES TIMEOUT 300)
