# Fuzz harnesses (tests/fuzz/fuzz_*.cpp) and their corpus replay.
#   - Always: fuzz_replay_<harness>, the same harness code with a plain main() (replay.cpp),
#     and the CTests fuzz.replay.<harness> that feed it every file of corpus/<harness>/.
#   - With -DMODMD_FUZZ=ON and clang: the libFuzzer binaries fuzz_<harness> (scripts/fuzz.sh
#     configures build-fuzz for them; scripts/sanitize.sh replays the corpus under ASan+UBSan).
option(MODMD_FUZZ "Build the libFuzzer harnesses (clang, -fsanitize=fuzzer)" OFF)
set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})

# Every plugin target of the tree (the scene harness loads the real built plugins).
function(modmd_collect_plugins dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  set(found "")
  foreach(t ${targets})
    if(t MATCHES "^modmd-plugin-")
      list(APPEND found ${t})
    endif()
  endforeach()
  foreach(s ${subdirs})
    modmd_collect_plugins(${s} sub)
    list(APPEND found ${sub})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
modmd_collect_plugins(${PROJECT_SOURCE_DIR}/plugins modmd_all_plugins)

function(modmd_fuzz_harness name)
  set(sources ${fuzz_dir}/fuzz_${name}.cpp ${fuzz_dir}/scratch.cpp)
  set(libs "")
  if(name STREQUAL "scene")
    list(APPEND libs modmd_core fmt::fmt ${CMAKE_DL_LIBS})
  else()
    list(APPEND libs modmd_from_file_readers)  # plugins/init/from-file
  endif()
  add_executable(fuzz_replay_${name} ${fuzz_dir}/replay.cpp ${sources})
  target_link_libraries(fuzz_replay_${name} PRIVATE ${libs})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work-${name})
  file(MAKE_DIRECTORY ${work})
  add_test(NAME fuzz.replay.${name} COMMAND fuzz_replay_${name} ${fuzz_dir}/corpus/${name} WORKING_DIRECTORY ${work})
  set_tests_properties(fuzz.replay.${name} PROPERTIES TIMEOUT 120 LABELS fuzz)
  if(MODMD_FUZZ)
    add_executable(fuzz_${name} ${sources})
    target_link_libraries(fuzz_${name} PRIVATE ${libs})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endfunction()

foreach(h scene xyz h5md)
  modmd_fuzz_harness(${h})
endforeach()
# The scene harness loads whatever plugins are built (a plugin that is missing is a diagnostic
# like any other); the scripts build them with this target, tolerating plugins that fail.
add_custom_target(modmd-fuzz-plugins DEPENDS ${modmd_all_plugins})
# Only the plugins that the scene corpus names (what scripts/sanitize.sh builds, to stay fast).
file(GLOB scene_corpus ${fuzz_dir}/corpus/scene/*)
# MODMD_FUZZ_SKIP_PLUGINS: plugins left out of the corpus-plugins target (scripts/sanitize.sh
# --quick leaves out cell-list, whose CGAL stencil code dominates a sanitizer build); scenes
# naming them then get the "unknown plugin" diagnostic, which is an accepted outcome.
set(MODMD_FUZZ_SKIP_PLUGINS "" CACHE STRING "plugins the fuzz corpus target does not build")
set(corpus_plugins "")
foreach(f ${scene_corpus})
  file(STRINGS ${f} lines REGEX "plugin *= *\"[a-z0-9-]+\"")
  foreach(l ${lines})
    string(REGEX MATCH "plugin *= *\"([a-z0-9-]+)\"" m "${l}")
    if(TARGET modmd-plugin-${CMAKE_MATCH_1} AND NOT CMAKE_MATCH_1 IN_LIST MODMD_FUZZ_SKIP_PLUGINS)
      list(APPEND corpus_plugins modmd-plugin-${CMAKE_MATCH_1})
    endif()
  endforeach()
endforeach()
list(REMOVE_DUPLICATES corpus_plugins)
add_custom_target(modmd-fuzz-corpus-plugins DEPENDS ${corpus_plugins})
add_custom_target(modmd-fuzz-replay DEPENDS fuzz_replay_scene fuzz_replay_xyz fuzz_replay_h5md)
if(MODMD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MODMD_FUZZ needs clang (libFuzzer): configure with CMAKE_CXX_COMPILER=clang++")
  endif()
  add_custom_target(modmd-fuzzers DEPENDS fuzz_scene fuzz_xyz fuzz_h5md)
endif()
