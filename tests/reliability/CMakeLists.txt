add_test(NAME reliability.checkpoint-signals
         COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_reliability.py --modmd $<TARGET_FILE:modmd>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/work --plugin-root ${CMAKE_BINARY_DIR}/tests/cli/plugin-dirs)
set_tests_properties(reliability.checkpoint-signals PROPERTIES TIMEOUT 900)
add_test(NAME reliability.attacks
         COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/attacks.py --modmd $<TARGET_FILE:modmd>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/work-attacks)
set_tests_properties(reliability.attacks PROPERTIES TIMEOUT 300)
