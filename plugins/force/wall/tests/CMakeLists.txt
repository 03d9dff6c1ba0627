# The wall with gravity: grains on an incline against the analytic rolling and sliding laws.
add_executable(test_wall_incline test_incline.cpp)
target_link_libraries(test_wall_incline PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_wall_incline modmd-plugin-particles modmd-plugin-gravity modmd-plugin-wall
  modmd-plugin-velocity-verlet)
add_test(NAME wall.incline COMMAND test_wall_incline)
set_tests_properties(wall.incline PROPERTIES TIMEOUT 300)
