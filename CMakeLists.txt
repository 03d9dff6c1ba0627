cmake_minimum_required(VERSION 3.22)
project(modmd VERSION 0.1.0 LANGUAGES C CXX)

# ---- options -------------------------------------------------------------------------------
option(MODMD_NATIVE "Compile with -march=native (binaries then only run on this CPU family)" OFF)
option(MODMD_BUILD_TESTS "Build the test suite" ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Layout of the build tree mirrors the install tree, so build/bin/modmd finds
# build/lib/modmd/plugins the same way an installed modmd finds its plugins.
include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(MODMD_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/modmd/plugins)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)

add_library(modmd_warnings INTERFACE)
target_compile_options(modmd_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(MODMD_NATIVE)
  add_compile_options(-march=native)
endif()

# ---- dependencies ----------------------------------------------------------------------------
find_package(Boost 1.74 REQUIRED)                 # Boost.DLL is header-only (with std::filesystem)
find_package(tomlplusplus REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)     # threads of the hot loops (libgomp comes with g++)
find_package(xsimd 8 REQUIRED)                   # the pair layer's SIMD type (header-only)

include(cmake/modmdPlugin.cmake)

add_subdirectory(core)
add_subdirectory(plugins)
add_subdirectory(apps)
if(MODMD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(bench)

# ---- SDK: headers, core library, CMake package -----------------------------------------------
include(CMakePackageConfigHelpers)
# Exported as modmd::core (what modmd_add_plugin links outside the tree), not modmd::modmd_core.
set_target_properties(modmd_core PROPERTIES EXPORT_NAME core)
install(TARGETS modmd_core EXPORT modmdTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY core/include/modmd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT modmdTargets NAMESPACE modmd:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modmd)
configure_package_config_file(cmake/modmdConfig.cmake.in
  ${PROJECT_BINARY_DIR}/modmdConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modmd)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/modmdConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/modmdConfig.cmake ${PROJECT_BINARY_DIR}/modmdConfigVersion.cmake
  cmake/modmdPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/modmd)
