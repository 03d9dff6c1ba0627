modmd_add_plugin(NAME from-file SOURCES from_file.cpp readers.cpp LIBRARIES ${HDF5_C_LIBRARIES} fmt::fmt)
target_include_directories(modmd-plugin-from-file PRIVATE ${HDF5_C_INCLUDE_DIRS})
