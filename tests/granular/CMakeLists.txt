# Granular plugins (other than the capillary bridges): sine-shear and drift-removal
# (test_drive), radii and the packers' distribution keys (test_radii), granular-temperature, msd
# and coordination (test_observables). Each ctest entry runs some test cases (doctest filters);
# the references are stated at the top of each source and in every test case.
set(granular_work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${granular_work})
function(granular_exe name)
  add_executable(test_granular_${name} test_${name}.cpp)
  target_link_libraries(test_granular_${name} PRIVATE modmd_test_main modmd_warnings)
  add_dependencies(test_granular_${name} modmd-plugin-lattice modmd-plugin-random modmd-plugin-maxwell-boltzmann
    modmd-plugin-velocity-verlet modmd-plugin-radii ${ARGN})
endfunction()
granular_exe(drive modmd-plugin-sine-shear modmd-plugin-drift-removal modmd-plugin-langevin modmd-plugin-thermo)
granular_exe(radii modmd-plugin-lubachevsky-stillinger modmd-plugin-soft-compress)
granular_exe(observables modmd-plugin-granular-temperature modmd-plugin-msd modmd-plugin-coordination
  modmd-plugin-langevin modmd-plugin-brute-force modmd-plugin-lennard-jones)
function(granular_test name exe filter)
  add_test(NAME granular.${name} COMMAND test_granular_${exe} "--test-case=${filter}" WORKING_DIRECTORY ${granular_work})
  set_tests_properties(granular.${name} PROPERTIES TIMEOUT 300)
endfunction()
granular_test(sine-shear drive "sine-shear:*")
granular_test(drift-removal drive "drift-removal:*")
granular_test(radii radii "radii:*")
granular_test(packers-distribution radii "packers:*")
granular_test(granular-temperature observables "granular-temperature:*")
granular_test(msd-ballistic observables "msd: ballistic*")
granular_test(msd-brownian observables "msd: brownian*")
granular_test(msd-state observables "msd: state*")
granular_test(coordination observables "coordination:*")
granular_test(msd-brownian-long observables "msd long:*")
set_tests_properties(granular.msd-brownian-long PROPERTIES LABELS long TIMEOUT 1800)
