# Integrators: plugin contracts and long oscillator runs in C++, the compare command's
# orders, stability limits and LJ reference through the CLI.
set(integ_plugins modmd-plugin-euler modmd-plugin-rk4 modmd-plugin-symplectic-euler modmd-plugin-leapfrog
  modmd-plugin-yoshida4 modmd-plugin-forest-ruth modmd-plugin-omelyan4 modmd-plugin-gsl-ode
  modmd-plugin-kepler modmd-plugin-kepler-orbit)
add_executable(test_integrators test_integrators.cpp)
target_link_libraries(test_integrators PRIVATE modmd_test_main)
target_compile_definitions(test_integrators PRIVATE PROBE_DIR="${PROJECT_BINARY_DIR}/tests/core/plugins")
add_dependencies(test_integrators modmd-plugin-probe-force ${integ_plugins})
add_test(NAME integrators.unit COMMAND test_integrators)

set(check ${CMAKE_CURRENT_SOURCE_DIR}/check_compare.py)
set(ex ${PROJECT_SOURCE_DIR}/examples)
set(wd ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME integrators.orders COMMAND ${MODMD_TEST_PYTHON} ${check} $<TARGET_FILE:modmd> ${ex} ${wd}/orders orders)
add_test(NAME integrators.stability
  COMMAND ${MODMD_TEST_PYTHON} ${check} $<TARGET_FILE:modmd> ${ex} ${wd}/stability stability)
# LJ: a small liquid (N = 256) by default; the N = 4000 example scene is a long test. The force
# jumps at the cutoff, so the adaptive reference needs many evaluations: tolerance 1e-10 here.
add_test(NAME integrators.lj-reference
  COMMAND ${MODMD_TEST_PYTHON} ${check} $<TARGET_FILE:modmd> ${ex} ${wd}/lj lj --set init.0.cells=[4,4,4]
          --equilibrate 200 --time 0.05 --dt 0.01,0.005 --integrators velocity-verlet,rk4 --reference-tol 1e-10)
add_test(NAME integrators.lj-reference-4000
  COMMAND ${MODMD_TEST_PYTHON} ${check} $<TARGET_FILE:modmd> ${ex} ${wd}/lj4000 lj
          --equilibrate 2000 --time 0.04 --dt 0.01,0.005 --integrators velocity-verlet,rk4,omelyan4 --reference-tol 1e-9)
set_tests_properties(integrators.lj-reference-4000 PROPERTIES LABELS long TIMEOUT 3600)
