# lennard-jones: energy, forces and virial against an independent pair sum (also with the
# portable and x86-64-v3 builds of the pair layer), the three variants against their closed
# forms, and the equation of state against Johnson, Zollweg & Gubbins (jzg_eos.hpp).
add_executable(test_lj_forces test_lj_forces.cpp)
target_link_libraries(test_lj_forces PRIVATE modmd_test_main)
add_test(NAME physics.lj-forces COMMAND test_lj_forces)
add_test(NAME physics.lj-forces.portable COMMAND test_lj_forces)
set_tests_properties(physics.lj-forces.portable PROPERTIES ENVIRONMENT "MODMD_NO_AVX512=1;MODMD_SIMD=portable")
add_test(NAME physics.lj-forces.x86-64-v3 COMMAND test_lj_forces)
set_tests_properties(physics.lj-forces.x86-64-v3 PROPERTIES ENVIRONMENT MODMD_SIMD=x86-64-v3)

add_executable(test_lj_variants test_variants.cpp)
target_link_libraries(test_lj_variants PRIVATE modmd_test_main)
add_test(NAME lj.variants COMMAND test_lj_variants)

add_executable(test_lj_eos test_eos.cpp)
target_link_libraries(test_lj_eos PRIVATE modmd_test_main)
add_test(NAME lj.eos-smoke COMMAND test_lj_eos -tc=smoke*,the*)
add_test(NAME lj.eos-long COMMAND test_lj_eos -tc=long*)
set_tests_properties(lj.eos-long PROPERTIES LABELS long TIMEOUT 3600)
