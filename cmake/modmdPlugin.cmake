# modmd_add_plugin(NAME <name> SOURCES <src>... [LIBRARIES <lib>...] [OUTPUT_DIRECTORY <dir>])
#
# Builds one modmd plugin: a shared library called modmd-<name>.so. The file name is how modmd
# finds a plugin without loading any other library, so it must match the name in the manifest.
# In the modmd tree it lands in build/lib/modmd/plugins and is installed next to the core.
function(modmd_add_plugin)
  cmake_parse_arguments(ARG "" "NAME;OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_SOURCES)
    message(FATAL_ERROR "modmd_add_plugin: NAME and SOURCES are required")
  endif()
  set(target modmd-plugin-${ARG_NAME})
  add_library(${target} MODULE ${ARG_SOURCES})
  set_target_properties(${target} PROPERTIES OUTPUT_NAME modmd-${ARG_NAME} PREFIX ""
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_compile_features(${target} PRIVATE cxx_std_20)
  if(TARGET modmd_core)
    target_link_libraries(${target} PRIVATE modmd_core ${ARG_LIBRARIES})
    if(TARGET modmd_warnings)
      target_link_libraries(${target} PRIVATE modmd_warnings)
    endif()
  else()
    target_link_libraries(${target} PRIVATE modmd::core ${ARG_LIBRARIES})
  endif()
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY})
  elseif(DEFINED MODMD_PLUGIN_OUTPUT_DIR)
    # Installed in <libdir>/modmd/plugins: libmodmd_core.so is two directories up (the global
    # CMAKE_INSTALL_RPATH $ORIGIN/../lib would point at <libdir>/modmd/lib).
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MODMD_PLUGIN_OUTPUT_DIR}
      INSTALL_RPATH "$ORIGIN/../..")
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/modmd/plugins)
  endif()
endfunction()
