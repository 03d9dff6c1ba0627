add_library(modmd_core SHARED src/params.cpp src/input_file.cpp src/registry.cpp src/scene.cpp src/h5md.cpp src/journal_vfd.cpp
                              src/checkpoint.cpp src/run_files.cpp src/guard.cpp src/simulation.cpp
                              src/components.cpp src/forces.cpp src/sampling.cpp src/failure_diagnostics.cpp
                              src/run_checkpoints.cpp src/step_loop.cpp src/statistics.cpp src/threads.cpp
                              src/h5md_reader.cpp src/progress.cpp src/describe.cpp)
add_library(modmd::core ALIAS modmd_core)
set_target_properties(modmd_core PROPERTIES OUTPUT_NAME modmd_core)
target_include_directories(modmd_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(modmd_core PUBLIC cxx_std_20)
# Threads of the SDK's pair layer and neighbour finders (modmd/parallel.hpp, modmd/pair.hpp):
# public, so that plugins built against the core (in the tree or with the SDK) compile the
# layer's loops with the same OpenMP runtime. (xsimd, the layer's SIMD type, is header-only in
# the system's include directory; Debian's xsimd CMake target names an xtl library it does not
# ship, so it is not linked.)
target_link_libraries(modmd_core PUBLIC OpenMP::OpenMP_CXX)
target_link_libraries(modmd_core PRIVATE modmd_warnings Boost::headers tomlplusplus::tomlplusplus fmt::fmt
                                         ${HDF5_C_LIBRARIES} ${CMAKE_DL_LIBS})
target_include_directories(modmd_core PRIVATE ${HDF5_C_INCLUDE_DIRS})
