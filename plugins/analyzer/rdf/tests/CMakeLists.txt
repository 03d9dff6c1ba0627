# rdf: g(r) of the LJ liquid near the triple point against the published first peak, and g = 1
# for an ideal gas (3D and 2D).
add_executable(test_lj_rdf test_rdf.cpp)
target_link_libraries(test_lj_rdf PRIVATE modmd_test_main)
add_test(NAME lj.rdf COMMAND test_lj_rdf)
set_tests_properties(lj.rdf PROPERTIES TIMEOUT 300)
