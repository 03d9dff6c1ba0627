# granular-temperature: a constructed velocity field against its analytic expectation.
add_executable(test_granular_temperature test_granular_temperature.cpp)
target_link_libraries(test_granular_temperature PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_granular_temperature modmd-plugin-granular-temperature modmd-plugin-random)
add_test(NAME granular.granular-temperature COMMAND test_granular_temperature)
set_tests_properties(granular.granular-temperature PROPERTIES TIMEOUT 300)
