# drift-removal: zero total momentum, relative velocities unchanged, the removed kinetic energy;
# every and axes; after langevin in a thermostat list.
add_executable(test_drift_removal test_drift_removal.cpp)
target_link_libraries(test_drift_removal PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_drift_removal modmd-plugin-drift-removal modmd-plugin-random modmd-plugin-radii
  modmd-plugin-maxwell-boltzmann modmd-plugin-velocity-verlet modmd-plugin-langevin modmd-plugin-thermo)
add_test(NAME granular.drift-removal COMMAND test_drift_removal)
set_tests_properties(granular.drift-removal PROPERTIES TIMEOUT 300)
