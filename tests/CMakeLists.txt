# Tests. A plugin's own tests live with it, in plugins/<kind>/<name>/tests/ (added at the end of
# this file); tests/<area>/ holds what crosses plugins, each with its own CMakeLists.txt:
#   cli, reliability, fuzz, output, examples, sdk, sweep, pictures: the program and its files;
#   core: the core library (with test plugins that probe it); pair: the SDK's pair layer;
#   physics: the LJ liquid as a system (lennard-jones, cell-list, velocity-verlet and the core's
#     threads together: NVE energy conservation, 1, 2 and 3 threads against each other);
#   thermostats: the five thermostats against one canonical reference in one ctest entry;
#   integrators: every integrator's contract in one ctest entry, and `modmd compare integrators`;
#   neighbours: `modmd compare neighbours` (every finder against brute force);
#   wetgranular: hertz and willett-bridge in one ctest entry, with the pair history they share.
# Helpers that several test folders include are in support/ (on modmd_test_main's include path).
# doctest for C++ unit tests; shell and Python (Debian's /usr/bin/python3) drivers for
# whole-program tests. Label long validation runs "long": the default preset excludes them (ctest
# --preset long runs them).
find_package(doctest REQUIRED)
set(MODMD_TEST_PYTHON /usr/bin/python3)
add_library(modmd_test_main STATIC support/doctest_main.cpp)
target_link_libraries(modmd_test_main PUBLIC doctest::doctest modmd_core fmt::fmt)
target_include_directories(modmd_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

# modmd_test_cases(<executable> <working directory> <ctest name> <doctest filter> ...): one ctest
# entry per name, running the doctest cases its filter selects, in a scratch working directory.
function(modmd_test_cases exe work)
  file(MAKE_DIRECTORY ${work})
  set(cases ${ARGN})
  while(cases)
    list(POP_FRONT cases name filter)
    add_test(NAME ${name} COMMAND ${exe} "--test-case=${filter}" WORKING_DIRECTORY ${work})
  endwhile()
endfunction()

file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  get_filename_component(name ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT name IN_LIST MODMD_EXCLUDE_DIRS)
    add_subdirectory(${dir})
  endif()
endforeach()

# Each plugin's own tests: plugins/<kind>/<name>/tests/CMakeLists.txt (built in
# build/plugins/<kind>/<name>/tests), after modmd_test_main and the test plugins above exist.
# A plugin left out by MODMD_EXCLUDE_DIRS leaves out its tests too.
file(GLOB plugin_test_lists ${PROJECT_SOURCE_DIR}/plugins/*/*/tests/CMakeLists.txt)
foreach(list ${plugin_test_lists})
  get_filename_component(dir ${list} DIRECTORY)
  get_filename_component(plugin_dir ${dir} DIRECTORY)
  get_filename_component(plugin ${plugin_dir} NAME)
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR} ${dir})
  if(NOT plugin IN_LIST MODMD_EXCLUDE_DIRS)
    add_subdirectory(${dir} ${PROJECT_BINARY_DIR}/${rel})
  endif()
endforeach()
