add_test(NAME output.h5md-readers
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_h5md.py $<TARGET_FILE:modmd>
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

add_executable(test_journal test_journal.cpp)
target_link_libraries(test_journal PRIVATE modmd_test_main ${HDF5_C_LIBRARIES})
target_include_directories(test_journal PRIVATE ${HDF5_C_INCLUDE_DIRS})
add_test(NAME output.journal COMMAND test_journal)

add_executable(test_h5md_reader test_h5md_reader.cpp)
target_link_libraries(test_h5md_reader PRIVATE modmd_test_main)
add_test(NAME output.h5md-reader COMMAND test_h5md_reader)

add_test(NAME output.viewers
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_viewers.py $<TARGET_FILE:modmd>
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(output.viewers PROPERTIES LABELS output TIMEOUT 120)

add_test(NAME output.plot-layout
  COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_plot_layout.py $<TARGET_FILE:modmd>
          ${PROJECT_BINARY_DIR}/share/modmd/python
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(output.plot-layout PROPERTIES LABELS output TIMEOUT 60)
