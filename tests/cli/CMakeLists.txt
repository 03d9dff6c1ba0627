# Whole-program tests of the modmd command line: broken scenes, hostile input files, plugin
# loading and misbehaving plugins.
# Drivers run with Debian's python (h5py) and get the modmd binary as their first argument.
set(MODMD_CLI_PLUGIN_ROOT ${CMAKE_CURRENT_BINARY_DIR}/plugin-dirs)
add_subdirectory(plugins)

add_test(NAME cli.bad-scenes
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bad_scenes.py $<TARGET_FILE:modmd>
          --plugin-root ${MODMD_CLI_PLUGIN_ROOT} --work ${CMAKE_CURRENT_BINARY_DIR}/work-bad-scenes)
add_test(NAME cli.plugin-loading
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/plugin_loading.py $<TARGET_FILE:modmd>
          --plugin-root ${MODMD_CLI_PLUGIN_ROOT} --work ${CMAKE_CURRENT_BINARY_DIR}/work-plugin-loading
          --abi-header ${PROJECT_SOURCE_DIR}/core/include/modmd/abi.hpp)
add_test(NAME cli.bad-plugins
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bad_plugins.py $<TARGET_FILE:modmd>
          --plugin-root ${MODMD_CLI_PLUGIN_ROOT} --work ${CMAKE_CURRENT_BINARY_DIR}/work-bad-plugins)
add_test(NAME cli.bad-inputs
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs.py $<TARGET_FILE:modmd>
          --work ${CMAKE_CURRENT_BINARY_DIR}/work-bad-inputs)
set_tests_properties(cli.bad-scenes cli.plugin-loading cli.bad-plugins cli.bad-inputs PROPERTIES TIMEOUT 120)
add_test(NAME cli.step-times
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/step_times.py $<TARGET_FILE:modmd>
          --work ${CMAKE_CURRENT_BINARY_DIR}/work-step-times)
set_tests_properties(cli.step-times PROPERTIES TIMEOUT 120)
add_test(NAME cli.compare-neighbours-keys
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare_neighbours_keys.py $<TARGET_FILE:modmd>
          --work ${CMAKE_CURRENT_BINARY_DIR}/work-compare-neighbours-keys)
set_tests_properties(cli.compare-neighbours-keys PROPERTIES TIMEOUT 120)
add_test(NAME cli.describe-every
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/describe_every.py $<TARGET_FILE:modmd>
          --work ${CMAKE_CURRENT_BINARY_DIR}/work-describe-every)
set_tests_properties(cli.describe-every PROPERTIES TIMEOUT 60)
add_test(NAME cli.wait-policy
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/wait_policy.py $<TARGET_FILE:modmd>
          --work ${CMAKE_CURRENT_BINARY_DIR}/work-wait-policy)
set_tests_properties(cli.wait-policy PROPERTIES TIMEOUT 120)
add_test(NAME cli.progress
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/progress.py $<TARGET_FILE:modmd>
          --examples ${PROJECT_SOURCE_DIR}/examples --work ${CMAKE_CURRENT_BINARY_DIR}/work-progress)
set_tests_properties(cli.progress PROPERTIES LABELS cli TIMEOUT 120)
