# radii: the moments of every distribution law, bidisperse counts, masses, bad combinations; and
# the same distribution keys in the packers (lubachevsky-stillinger, soft-compress). Each ctest
# entry runs some test cases (doctest filters).
add_executable(test_radii test_radii.cpp)
target_link_libraries(test_radii PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_radii modmd-plugin-radii modmd-plugin-lattice modmd-plugin-lubachevsky-stillinger
  modmd-plugin-soft-compress)
modmd_test_cases(test_radii ${CMAKE_CURRENT_BINARY_DIR}/work
  granular.radii "radii:*"
  granular.packers-distribution "packers:*")
set_tests_properties(granular.radii granular.packers-distribution PROPERTIES TIMEOUT 300)
