# lattice: vacancies (count below the number of sites).
add_executable(test_lattice test_lattice.cpp)
target_link_libraries(test_lattice PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_lattice modmd-plugin-lattice)
add_test(NAME packing.lattice-vacancies COMMAND test_lattice)
