# soft-compress: the target packing fraction with small overlaps; the report file goes into a
# scratch working directory.
add_executable(test_soft_compress test_soft_compress.cpp)
target_link_libraries(test_soft_compress PRIVATE modmd_test_main modmd_warnings)
add_dependencies(test_soft_compress modmd-plugin-soft-compress)
set(soft_compress_work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${soft_compress_work})
add_test(NAME packing.soft-compress COMMAND test_soft_compress WORKING_DIRECTORY ${soft_compress_work})
