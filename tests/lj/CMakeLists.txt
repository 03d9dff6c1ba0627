add_executable(test_lj_eos test_eos.cpp)
target_link_libraries(test_lj_eos PRIVATE modmd_test_main)
add_test(NAME lj.eos-smoke COMMAND test_lj_eos -tc=smoke*,the*)
add_test(NAME lj.eos-long COMMAND test_lj_eos -tc=long*)
set_tests_properties(lj.eos-long PROPERTIES LABELS long TIMEOUT 3600)

add_executable(test_lj_rdf test_rdf.cpp)
target_link_libraries(test_lj_rdf PRIVATE modmd_test_main)
add_test(NAME lj.rdf COMMAND test_lj_rdf)
set_tests_properties(lj.rdf PROPERTIES TIMEOUT 300)

add_executable(test_lj_variants test_variants.cpp)
target_link_libraries(test_lj_variants PRIVATE modmd_test_main)
add_test(NAME lj.variants COMMAND test_lj_variants)
