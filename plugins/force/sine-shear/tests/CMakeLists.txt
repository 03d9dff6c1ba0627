# sine-shear: the formula on random particles, the sign at known points, unwrapped positions,
# and the errors for a bad axis.
add_executable(test_sine_shear test_sine_shear.cpp)
target_link_libraries(test_sine_shear PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_sine_shear modmd-plugin-random modmd-plugin-sine-shear)
add_test(NAME granular.sine-shear COMMAND test_sine_shear)
set_tests_properties(granular.sine-shear PROPERTIES TIMEOUT 300)
