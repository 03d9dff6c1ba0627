# cell-list: the pair set against an independent all-pairs search (every geometry and mode, the
# portable kernels too), huge and dilute boxes under a memory limit, and the cell tiling's
# translation-invariant stencil against its per-cell table.
add_executable(test_cell_list test_cell_list.cpp)
target_link_libraries(test_cell_list PRIVATE modmd_test_main)
add_test(NAME physics.cell-list COMMAND test_cell_list "--test-case-exclude=huge and dilute boxes*")
# huge and dilute boxes under a 1 GB address-space limit and a timeout: a cell grid without bound
# fails at once, a hang fails in a minute
add_test(NAME physics.cell-list.huge-boxes
         COMMAND sh -c "ulimit -v 1048576 && exec \"$0\" \"$@\"" $<TARGET_FILE:test_cell_list>
                 "--test-case=huge and dilute boxes*")
set_tests_properties(physics.cell-list.huge-boxes PROPERTIES TIMEOUT 60)
# the compact list form's portable decoding (against the plain form)
add_test(NAME physics.cell-list.compact-portable COMMAND test_cell_list --test-case=compact*)
set_tests_properties(physics.cell-list.compact-portable PROPERTIES ENVIRONMENT MODMD_NO_AVX512=1)
# the exact rebuild test against all-pair forces with the portable kernels (which take listed-plain
# pairs without minimum image, as the test of a wrongly kept image needs)
add_test(NAME physics.cell-list.rebuild-portable COMMAND test_cell_list "--test-case=rebuild = exact*")
set_tests_properties(physics.cell-list.rebuild-portable PROPERTIES ENVIRONMENT MODMD_NO_AVX512=1)

add_executable(test_cell_geometries test_cell_geometries.cpp)
target_link_libraries(test_cell_geometries PRIVATE modmd_test_main)
add_test(NAME physics.cell-geometries COMMAND test_cell_geometries)

# the cell tiling's translation-invariant stencil against its per-cell table (the plugin's tiling library)
add_executable(test_tiling test_tiling.cpp)
target_link_libraries(test_tiling PRIVATE modmd_test_main modmd_cell_tiling)
add_test(NAME physics.cell-tiling COMMAND test_tiling)
set_tests_properties(physics.cell-tiling PROPERTIES TIMEOUT 300)  # (a hang in the stencil derivation fails)
