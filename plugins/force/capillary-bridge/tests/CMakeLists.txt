# capillary-bridge: the bridge physics against the analytic potential and the thesis' phase
# picture, and its kernels (every instruction-set build, 1 and 2 threads) against each other.
add_executable(test_wet_granular test_wet_granular.cpp)
target_link_libraries(test_wet_granular PRIVATE modmd_test_main)
add_test(NAME wetgranular.physics COMMAND test_wet_granular)
set_tests_properties(wetgranular.physics PROPERTIES TIMEOUT 900)

add_executable(test_bridge_kernels test_bridge_kernels.cpp)
target_link_libraries(test_bridge_kernels PRIVATE modmd_test_main)
add_test(NAME wetgranular.bridge-kernels COMMAND test_bridge_kernels)
set_tests_properties(wetgranular.bridge-kernels PROPERTIES TIMEOUT 600)
# the same with the x86-64-v3 build (AVX2) against the portable one
add_test(NAME wetgranular.bridge-kernels.x86-64-v3 COMMAND test_bridge_kernels)
set_tests_properties(wetgranular.bridge-kernels.x86-64-v3 PROPERTIES TIMEOUT 600 ENVIRONMENT MODMD_SIMD=x86-64-v3)
