modmd_add_plugin(NAME from-file SOURCES from_file.cpp readers.cpp LIBRARIES fmt::fmt)
