# Tests: tests/<area>/ each with its own CMakeLists.txt. doctest for C++ unit tests; shell and
# Python (Debian's /usr/bin/python3) drivers for whole-program tests. Label long validation
# runs "long": the default preset excludes them (ctest --preset long runs them).
find_package(doctest REQUIRED)
set(MODMD_TEST_PYTHON /usr/bin/python3)
add_library(modmd_test_main STATIC support/doctest_main.cpp)
target_link_libraries(modmd_test_main PUBLIC doctest::doctest modmd_core fmt::fmt)
target_include_directories(modmd_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)

file(GLOB test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${test_dirs})
  get_filename_component(name ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT name IN_LIST MODMD_EXCLUDE_DIRS)
    add_subdirectory(${dir})
  endif()
endforeach()
# Plugins' own test folders (until a glob picks up plugins/<kind>/<name>/tests).
add_subdirectory(${PROJECT_SOURCE_DIR}/plugins/force/hertz-mindlin/tests ${CMAKE_CURRENT_BINARY_DIR}/plugin-hertz-mindlin)
add_subdirectory(${PROJECT_SOURCE_DIR}/plugins/force/linear-spring-dashpot/tests ${CMAKE_CURRENT_BINARY_DIR}/plugin-linear-spring-dashpot)
add_subdirectory(${PROJECT_SOURCE_DIR}/plugins/force/wall/tests ${CMAKE_CURRENT_BINARY_DIR}/plugin-wall)
