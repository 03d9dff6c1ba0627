# msd: ballistic and Brownian free particles against the exact and Einstein results, and the
# analyzer's state through save/load, re-sorting and checkpoints. Each ctest entry runs some test
# cases (doctest filters) in a scratch working directory (the checkpoint case writes files).
add_executable(test_msd test_msd.cpp)
target_link_libraries(test_msd PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_msd modmd-plugin-msd modmd-plugin-random modmd-plugin-maxwell-boltzmann
  modmd-plugin-velocity-verlet modmd-plugin-langevin modmd-plugin-drift-removal modmd-plugin-brute-force
  modmd-plugin-cell-list modmd-plugin-lennard-jones)
modmd_test_cases(test_msd ${CMAKE_CURRENT_BINARY_DIR}/work
  granular.msd-ballistic "msd: ballistic*"
  granular.msd-brownian "msd: brownian*"
  granular.msd-state "msd: state*"
  granular.msd-brownian-long "msd long:*")
set_tests_properties(granular.msd-ballistic granular.msd-brownian granular.msd-state PROPERTIES TIMEOUT 300)
set_tests_properties(granular.msd-brownian-long PROPERTIES LABELS long TIMEOUT 1800)
