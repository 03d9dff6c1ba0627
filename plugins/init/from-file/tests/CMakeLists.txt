# from-file initializer: extended XYZ and H5MD input. The test writes its files into a scratch
# directory (its working directory), so relative paths in the scenes resolve there.
add_executable(test_from_file test_from_file.cpp)
target_link_libraries(test_from_file PRIVATE modmd_test_main modmd_warnings ${HDF5_C_LIBRARIES})
target_include_directories(test_from_file PRIVATE ${HDF5_C_INCLUDE_DIRS})
# The plugins its scenes load (they are found next to libmodmd_core at run time).
add_dependencies(test_from_file modmd-plugin-from-file modmd-plugin-lattice modmd-plugin-maxwell-boltzmann
  modmd-plugin-random modmd-plugin-cell-list modmd-plugin-lennard-jones modmd-plugin-velocity-verlet)

set(from_file_work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${from_file_work})
add_test(NAME from-file COMMAND test_from_file WORKING_DIRECTORY ${from_file_work})
