# A modmd plugin built outside the modmd tree, against an installed modmd SDK:
#
#   cmake --install <modmd build dir> --prefix ~/modmd        # once, from the modmd tree
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=~/modmd
#   cmake --build build                                       # -> build/modmd-constant-force.so
#
# find_package(modmd) provides the imported target modmd::core (headers, C++20) and the
# function modmd_add_plugin(), which builds a MODULE library named modmd-<name>.so with hidden
# visibility (only the two entry points defined by MODMD_PLUGIN are exported).
cmake_minimum_required(VERSION 3.22)
project(modmd-constant-force VERSION 1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(modmd 0.1 REQUIRED)

modmd_add_plugin(NAME constant-force SOURCES constant_force.cpp)

# The plugin's own test: drives it through the SDK's host API (modmd/scene.hpp,
# modmd/simulation.hpp). `ctest --test-dir build` after building.
option(CONSTANT_FORCE_BUILD_TESTS "Build the test of the constant-force plugin" ON)
if(CONSTANT_FORCE_BUILD_TESTS)
  enable_testing()
  add_executable(test_constant_force test_constant_force.cpp)
  target_link_libraries(test_constant_force PRIVATE modmd::core)
  add_test(NAME constant-force COMMAND test_constant_force)
  # Load the plugin just built (and nothing from the caller's MODMD_PLUGIN_PATH).
  set_tests_properties(constant-force PROPERTIES
    ENVIRONMENT "MODMD_PLUGIN_PATH=$<TARGET_FILE_DIR:modmd-plugin-constant-force>")
endif()
