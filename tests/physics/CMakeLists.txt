add_executable(test_lj_forces test_lj_forces.cpp)
target_link_libraries(test_lj_forces PRIVATE modmd_test_main)
add_test(NAME physics.lj-forces COMMAND test_lj_forces)

add_executable(test_cell_list test_cell_list.cpp)
target_link_libraries(test_cell_list PRIVATE modmd_test_main)
add_test(NAME physics.cell-list COMMAND test_cell_list "--test-case-exclude=huge and dilute boxes*")
# huge and dilute boxes under a 1 GB address-space limit and a timeout: a cell grid without bound
# fails at once, a hang fails in a minute
add_test(NAME physics.cell-list.huge-boxes
         COMMAND sh -c "ulimit -v 1048576 && exec \"$0\" \"$@\"" $<TARGET_FILE:test_cell_list>
                 "--test-case=huge and dilute boxes*")
set_tests_properties(physics.cell-list.huge-boxes PROPERTIES TIMEOUT 60)

add_executable(test_nve test_nve.cpp)
target_link_libraries(test_nve PRIVATE modmd_test_main)
add_test(NAME physics.nve-energy COMMAND test_nve)
set_tests_properties(physics.nve-energy PROPERTIES TIMEOUT 600)

add_executable(test_cell_geometries test_cell_geometries.cpp)
target_link_libraries(test_cell_geometries PRIVATE modmd_test_main)
add_test(NAME physics.cell-geometries COMMAND test_cell_geometries)

add_executable(test_threads test_threads.cpp)
target_link_libraries(test_threads PRIVATE modmd_test_main)
add_test(NAME physics.threads COMMAND test_threads)
# the same with the portable builds (the pair layer's SSE2 build, the cell list's portable kernels)
add_test(NAME physics.threads.portable COMMAND test_threads)
set_tests_properties(physics.threads.portable PROPERTIES ENVIRONMENT "MODMD_NO_AVX512=1;MODMD_SIMD=portable")
add_test(NAME physics.lj-forces.portable COMMAND test_lj_forces)
set_tests_properties(physics.lj-forces.portable PROPERTIES ENVIRONMENT "MODMD_NO_AVX512=1;MODMD_SIMD=portable")
add_test(NAME physics.lj-forces.x86-64-v3 COMMAND test_lj_forces)
set_tests_properties(physics.lj-forces.x86-64-v3 PROPERTIES ENVIRONMENT MODMD_SIMD=x86-64-v3)
# the compact list form's portable decoding (against the plain form)
add_test(NAME physics.cell-list.compact-portable COMMAND test_cell_list --test-case=compact*)
set_tests_properties(physics.cell-list.compact-portable PROPERTIES ENVIRONMENT MODMD_NO_AVX512=1)
# the exact rebuild test against all-pair forces with the portable kernels (which take listed-plain
# pairs without minimum image, as the test of a wrongly kept image needs)
add_test(NAME physics.cell-list.rebuild-portable COMMAND test_cell_list "--test-case=rebuild = exact*")
set_tests_properties(physics.cell-list.rebuild-portable PROPERTIES ENVIRONMENT MODMD_NO_AVX512=1)

# the cell tiling's translation-invariant stencil against its per-cell table (plugin sources)
add_executable(test_tiling test_tiling.cpp ${PROJECT_SOURCE_DIR}/plugins/neighbours/cell-list/tiling.cpp
  ${PROJECT_SOURCE_DIR}/plugins/neighbours/cell-list/cell_distance.cpp)
target_include_directories(test_tiling PRIVATE ${PROJECT_SOURCE_DIR}/plugins/neighbours/cell-list)
target_link_libraries(test_tiling PRIVATE modmd_test_main CGAL::CGAL)
add_test(NAME physics.cell-tiling COMMAND test_tiling)
set_tests_properties(physics.cell-tiling PROPERTIES TIMEOUT 300)  # (a hang in the stencil derivation fails)
