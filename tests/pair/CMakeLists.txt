# The pair layer's own test, compiled once per instruction-set level (the SIMD width is a
# compile-time constant of the layer): portable, x86-64-v3 and x86-64-v4. A level the processor
# does not run is skipped (exit 77).
foreach(level portable x86-64-v3 x86-64-v4)
  set(exe test_pair_layer_${level})
  add_executable(${exe} test_pair_layer.cpp)
  target_link_libraries(${exe} PRIVATE modmd_test_main)
  target_compile_options(${exe} PRIVATE -ffp-contract=off)
  if(NOT level STREQUAL portable)
    target_compile_options(${exe} PRIVATE -march=${level})
    set(flag ${level})
  else()
    set(flag x86-64)
  endif()
  add_test(NAME pair.layer.${level}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_if_supported.sh ${flag} $<TARGET_FILE:${exe}>)
  set_tests_properties(pair.layer.${level} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()
