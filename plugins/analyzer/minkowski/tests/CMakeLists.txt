# Minkowski functionals of unions of balls: exact cases, Boolean model, plugin and CLI.
add_executable(test_minkowski_exact test_exact.cpp)
target_link_libraries(test_minkowski_exact PRIVATE modmd_test_main modmd_minkowski_geometry)
add_test(NAME minkowski.exact COMMAND test_minkowski_exact)
set_tests_properties(minkowski.exact PROPERTIES TIMEOUT 120)

add_executable(test_minkowski_boolean test_boolean.cpp)
target_link_libraries(test_minkowski_boolean PRIVATE modmd_test_main modmd_minkowski_geometry)
add_test(NAME minkowski.boolean COMMAND test_minkowski_boolean -tce=long*)
add_test(NAME minkowski.boolean-long COMMAND test_minkowski_boolean -tc=long*)
set_tests_properties(minkowski.boolean PROPERTIES TIMEOUT 300)
set_tests_properties(minkowski.boolean-long PROPERTIES LABELS long TIMEOUT 3600)

add_executable(test_minkowski_voxel test_voxel.cpp)
target_link_libraries(test_minkowski_voxel PRIVATE modmd_test_main modmd_minkowski_geometry)
add_test(NAME minkowski.voxel COMMAND test_minkowski_voxel)
set_tests_properties(minkowski.voxel PROPERTIES TIMEOUT 300)

# the analyzer in a run and `modmd minkowski` on its output (H5MD and extended XYZ)
add_test(NAME minkowski.cli
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py $<TARGET_FILE:modmd>
          ${CMAKE_CURRENT_BINARY_DIR}/work-cli)
set_tests_properties(minkowski.cli PROPERTIES TIMEOUT 300)

# LJ near the critical point: Gaussian approximation vs the full effective functionals
add_test(NAME minkowski.lj-gauss
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_lj.py $<TARGET_FILE:modmd>
          ${CMAKE_CURRENT_BINARY_DIR}/work-lj)
set_tests_properties(minkowski.lj-gauss PROPERTIES TIMEOUT 300)
