# Frictional contacts against LAMMPS (Debian's lmp): hertz-mindlin and linear-spring-dashpot in an
# oblique impact of spinning grains (in.oblique, contact.* here and in linear-spring-dashpot/tests).
add_executable(test_friction_lammps test_lammps.cpp)
target_link_libraries(test_friction_lammps PRIVATE modmd_test_main modmd_warnings)
target_compile_definitions(test_friction_lammps PRIVATE MODMD_FRICTION_TESTS="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(test_friction_lammps modmd-plugin-particles modmd-plugin-brute-force modmd-plugin-hertz-mindlin
  modmd-plugin-linear-spring-dashpot modmd-plugin-velocity-verlet)
add_test(NAME hertz-mindlin.lammps COMMAND test_friction_lammps)
set_tests_properties(hertz-mindlin.lammps PROPERTIES TIMEOUT 300)
