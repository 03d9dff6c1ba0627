# modmd sweep and modmd fit (docs/shear-transition.md). Python drivers (Debian's python3) get the
# modmd binary as their first argument.
set(sweep_drivers expand workers resume fit)
foreach(t ${sweep_drivers})
  add_test(NAME sweep.${t}
    COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py ${t} $<TARGET_FILE:modmd>
            --scene ${PROJECT_SOURCE_DIR}/examples/wet-granular-small.toml
            --work ${CMAKE_CURRENT_BINARY_DIR}/work-${t})
  set_tests_properties(sweep.${t} PROPERTIES TIMEOUT 180)
endforeach()
