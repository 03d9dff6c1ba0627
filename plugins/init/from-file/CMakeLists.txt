# The extended XYZ and H5MD readers, a library of their own so that the fuzz harnesses
# (tests/fuzz) run the code the plugin runs.
add_library(modmd_from_file_readers STATIC readers.cpp)
set_target_properties(modmd_from_file_readers PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(modmd_from_file_readers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(modmd_from_file_readers PUBLIC modmd_core fmt::fmt ${HDF5_C_LIBRARIES} PRIVATE modmd_warnings)
modmd_add_plugin(NAME from-file SOURCES from_file.cpp LIBRARIES modmd_from_file_readers)
