# One directory per plugin: plugins/<kind>/<name>/ with its source, README and CMakeLists.txt.
# MODMD_EXCLUDE_DIRS (a list of directory names) leaves some out, e.g. a plugin in progress.
file(GLOB plugin_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*/*)
foreach(dir ${plugin_dirs})
  get_filename_component(name ${dir} NAME)
  if(EXISTS ${dir}/CMakeLists.txt AND NOT name IN_LIST MODMD_EXCLUDE_DIRS)
    add_subdirectory(${dir})
  endif()
endforeach()
