# Dense frictional grains: energy books and checkpoint-and-continue (both contact models).
add_executable(test_friction_books test_books.cpp)
target_link_libraries(test_friction_books PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_friction_books modmd-plugin-particles modmd-plugin-cell-list modmd-plugin-hertz-mindlin
  modmd-plugin-linear-spring-dashpot modmd-plugin-velocity-verlet modmd-plugin-thermo)
add_test(NAME linear-spring-dashpot.books COMMAND test_friction_books)
set_tests_properties(linear-spring-dashpot.books PROPERTIES TIMEOUT 300)
