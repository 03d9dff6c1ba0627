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
# A pair force written as an evaluator (modmd/pair.hpp). SIMD: built once per instruction-set
# level (modmd-morse.so, x86-64-v3/ and x86-64-v4/modmd-morse.so); modmd loads the widest the
# processor runs.
modmd_add_plugin(NAME morse SOURCES morse.cpp SIMD)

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
  # morse against an all-pairs sum, once per instruction-set build
  add_executable(test_morse test_morse.cpp)
  target_link_libraries(test_morse PRIVATE modmd::core)
  foreach(level widest x86-64-v3 portable)
    add_test(NAME morse-${level} COMMAND test_morse)
    set(env "MODMD_PLUGIN_PATH=$<TARGET_FILE_DIR:modmd-plugin-morse>")
    if(NOT level STREQUAL widest)
      list(APPEND env "MODMD_SIMD=${level}")
    endif()
    set_tests_properties(morse-${level} PROPERTIES ENVIRONMENT "${env}")
  endforeach()
endif()
