# modmd sweep and modmd fit (docs/shear-transition.md). Python drivers (Debian's python3) get the
# modmd binary as their first argument.
set(sweep_drivers expand workers resume fit fit-window)
foreach(t ${sweep_drivers})
  add_test(NAME sweep.${t}
    COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py ${t} $<TARGET_FILE:modmd>
            --scene ${PROJECT_SOURCE_DIR}/examples/wet-granular-small.toml
            --work ${CMAKE_CURRENT_BINARY_DIR}/work-${t})
  set_tests_properties(sweep.${t} PROPERTIES TIMEOUT 180)
endforeach()

# mpirun -n 2 modmd sweep: when modmd was built with MPI (apps/CMakeLists.txt) and mpirun exists
find_package(MPI COMPONENTS C QUIET)
find_program(MODMD_MPIRUN mpirun)
if(MPI_C_FOUND AND MODMD_MPIRUN)
  add_test(NAME sweep.mpi
    COMMAND ${MODMD_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_test.py mpi $<TARGET_FILE:modmd>
            --scene ${PROJECT_SOURCE_DIR}/examples/wet-granular-small.toml
            --work ${CMAKE_CURRENT_BINARY_DIR}/work-mpi --mpirun ${MODMD_MPIRUN})
  set_tests_properties(sweep.mpi PROPERTIES TIMEOUT 180)
endif()
