# lubachevsky-stillinger: one executable; each ctest entry runs some of its test cases (doctest
# filters). The scenes write small report files into a scratch working directory.
add_executable(test_lubachevsky_stillinger test_lubachevsky_stillinger.cpp)
target_link_libraries(test_lubachevsky_stillinger PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_lubachevsky_stillinger modmd-plugin-lubachevsky-stillinger modmd-plugin-from-file)
modmd_test_cases(test_lubachevsky_stillinger ${CMAKE_CURRENT_BINARY_DIR}/work
  packing.ls-no-overlaps "ls: no overlaps*"
  packing.ls-radii "ls: polydisperse ratios*"
  packing.ls-jam-500 "ls: 3D N = 500*"
  packing.ls-jam-4000 "ls: 3D N = 4000*"
  packing.ls-2d-bidisperse-4000 "ls: 2D bidisperse*"
  packing.ls-seeds "ls: same seed*"
  packing.ls-errors "ls: too few*"
  packing.ls-output-roundtrip "ls: steps = 0*"
  packing.ls-static-pressure "ls: plain LS keeps*"
  packing.neighbour-count-reference "ls: neighbour count*"
  packing.ls-constant-rate-4000 "ls long: 3D N = 4000*"
  packing.ls-slow-crystallises "ls long: very slow*"
  packing.ls-isostatic "ls long: slow final compression*")
set_tests_properties(packing.ls-constant-rate-4000 packing.ls-slow-crystallises packing.ls-isostatic
  PROPERTIES LABELS long TIMEOUT 900)
set_tests_properties(packing.ls-jam-4000 packing.ls-2d-bidisperse-4000 PROPERTIES TIMEOUT 300)
