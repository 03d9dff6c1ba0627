# The packing analyzer: reference lattices (read by from-file from files the test writes into a
# scratch working directory) and a jammed lubachevsky-stillinger packing.
add_executable(test_packing_analyzer test_packing_analyzer.cpp)
target_link_libraries(test_packing_analyzer PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_packing_analyzer modmd-plugin-packing modmd-plugin-from-file
  modmd-plugin-lubachevsky-stillinger)
modmd_test_cases(test_packing_analyzer ${CMAKE_CURRENT_BINARY_DIR}/work
  packing.analyzer-reference "packing analyzer: fcc*"
  packing.analyzer-ls "packing analyzer on an LS*"
  packing.analyzer-rattlers "packing analyzer: rattlers*")
