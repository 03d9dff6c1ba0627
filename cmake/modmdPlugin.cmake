# modmd_add_plugin(NAME <name> SOURCES <src>... [LIBRARIES <lib>...] [OUTPUT_DIRECTORY <dir>] [SIMD])
#
# Builds one modmd plugin: a shared library called modmd-<name>.so. The file name is how modmd
# finds a plugin without loading any other library, so it must match the name in the manifest.
# In the modmd tree it lands in build/lib/modmd/plugins and is installed next to the core.
#
# SIMD (pair forces written as evaluators, modmd/pair.hpp): the plugin is built once per x86-64
# instruction-set level, the portable one (SSE2) as modmd-<name>.so and x86-64-v3 (AVX2, FMA)
# and x86-64-v4 (AVX-512) as x86-64-v3/modmd-<name>.so and x86-64-v4/modmd-<name>.so beside
# it; the registry loads the widest the processor runs (docs/writing-plugins.md). Every level is
# compiled with -ffp-contract=off, so that all of them compute a pair with the same basic
# floating-point operations (docs/writing-plugins.md lists the exceptions), and with
# -fno-trapping-math -fno-math-errno: no floating-point operation is relied on to trap or to set
# errno, so the compiler may compute what depends only on loop invariants (a pair's radii when all
# radii are equal) once, outside the pair loop. Results stay IEEE (no reassociation).
set(MODMD_SIMD_LEVELS x86-64-v3 x86-64-v4)

function(_modmd_plugin_target target name sources libraries)
  add_library(${target} MODULE ${sources})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME modmd-${name} PREFIX ""
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_features(${target} PRIVATE cxx_std_20)
  if(TARGET modmd_core)
    target_link_libraries(${target} PRIVATE modmd_core ${libraries})
    if(TARGET modmd_warnings)
      target_link_libraries(${target} PRIVATE modmd_warnings)
    endif()
  else()
    target_link_libraries(${target} PRIVATE modmd::core ${libraries})
  endif()
endfunction()

# Where a plugin (or one level of it, `subdir`) is written and installed.
function(_modmd_plugin_place target outdir subdir)
  if(outdir)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${outdir}/${subdir})
  elseif(DEFINED MODMD_PLUGIN_OUTPUT_DIR)
    # Installed in <libdir>/modmd/plugins[/<level>]: libmodmd_core.so is two (three) directories
    # up (the global CMAKE_INSTALL_RPATH $ORIGIN/../lib would point at <libdir>/modmd/lib).
    if(subdir)
      set(rpath "$ORIGIN/../../..")
    else()
      set(rpath "$ORIGIN/../..")
    endif()
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MODMD_PLUGIN_OUTPUT_DIR}/${subdir}
      INSTALL_RPATH "${rpath}")
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/modmd/plugins/${subdir})
  elseif(subdir)  # outside the modmd tree: the levels beside the portable build
    if(CMAKE_LIBRARY_OUTPUT_DIRECTORY)
      set(base ${CMAKE_LIBRARY_OUTPUT_DIRECTORY})
    else()
      set(base ${CMAKE_CURRENT_BINARY_DIR})
    endif()
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${base}/${subdir})
  endif()
endfunction()

function(modmd_add_plugin)
  cmake_parse_arguments(ARG "SIMD" "NAME;OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "modmd_add_plugin: NAME and SOURCES are required")
  endif()
  set(target modmd-plugin-${ARG_NAME})
  _modmd_plugin_target(${target} ${ARG_NAME} "${ARG_SOURCES}" "${ARG_LIBRARIES}")
  _modmd_plugin_place(${target} "${ARG_OUTPUT_DIRECTORY}" "")
  if(ARG_SIMD)
    set(simd_flags -ffp-contract=off -fno-trapping-math -fno-math-errno)
    target_compile_options(${target} PRIVATE ${simd_flags})
    foreach(level ${MODMD_SIMD_LEVELS})
      set(t ${target}-${level})
      _modmd_plugin_target(${t} ${ARG_NAME} "${ARG_SOURCES}" "${ARG_LIBRARIES}")
      target_compile_options(${t} PRIVATE -march=${level} ${simd_flags})
      _modmd_plugin_place(${t} "${ARG_OUTPUT_DIRECTORY}" ${level})
      add_dependencies(${target} ${t})  # building the plugin builds all its levels
    endforeach()
  endif()
endfunction()
