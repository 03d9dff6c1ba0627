add_test(NAME pictures.plot-render-export
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_pictures.py $<TARGET_FILE:modmd>
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(pictures.plot-render-export PROPERTIES TIMEOUT 300)
