# The SDK round trip, as a plugin author would do it: install this build tree into a scratch
# prefix, configure and build examples/third-party-plugin against the installed CMake package
# (find_package(modmd) + modmd_add_plugin), load the result into the installed modmd and check
# that the plugin acts (exact trajectory of free particles under a constant force, energy).
# It installs whatever is built: build everything first (cmake --build), then ctest -L sdk.
add_test(NAME sdk.third-party-plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_sdk_test.sh
          ${CMAKE_COMMAND} ${CMAKE_CTEST_COMMAND} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/sdk-work ${MODMD_TEST_PYTHON} $<CONFIG>
          ${CMAKE_CXX_COMPILER} ${CMAKE_MAKE_PROGRAM})
set_tests_properties(sdk.third-party-plugin PROPERTIES LABELS sdk TIMEOUT 600
  # the installed files come from these; ctest cannot build them, but a missing one must show
  REQUIRED_FILES "$<TARGET_FILE:modmd>;$<TARGET_FILE:modmd_core>;$<TARGET_FILE:modmd-plugin-velocity-verlet>")
