add_executable(modmd modmd/main.cpp modmd/commands.cpp modmd/python_tools.cpp modmd/compare_integrators.cpp modmd/compare_neighbours.cpp
  modmd/isotherms.cpp modmd/minkowski.cpp)
target_link_libraries(modmd PRIVATE modmd_core modmd_warnings fmt::fmt CLI11::CLI11 tomlplusplus::tomlplusplus)
# modmd isotherms writes its table as HDF5 too
target_link_libraries(modmd PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(modmd PRIVATE ${HDF5_C_INCLUDE_DIRS})
# modmd sweep (forks runs of itself) and modmd fit (GSL nonlinear least squares)
find_package(GSL REQUIRED)
target_sources(modmd PRIVATE modmd/sweep.cpp modmd/fit.cpp)
target_link_libraries(modmd PRIVATE GSL::gsl)
# mpirun -n K modmd sweep: only when an MPI development package is installed (libopenmpi-dev)
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  target_link_libraries(modmd PRIVATE MPI::MPI_C)
  target_compile_definitions(modmd PRIVATE MODMD_HAVE_MPI)
endif()
install(TARGETS modmd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# Python tools behind modmd plot/render/export, copied beside the binary: <bin>/../share/modmd/python.
file(GLOB modmd_python_tools ${CMAKE_CURRENT_SOURCE_DIR}/modmd/python/*.py)
foreach(tool ${modmd_python_tools})
  get_filename_component(tool_name ${tool} NAME)
  configure_file(${tool} ${PROJECT_BINARY_DIR}/share/modmd/python/${tool_name} COPYONLY)
endforeach()
install(FILES ${modmd_python_tools} DESTINATION ${CMAKE_INSTALL_DATADIR}/modmd/python)

# The Python module (apps/python, docs/python.md)
add_subdirectory(python)
