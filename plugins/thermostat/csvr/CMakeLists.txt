modmd_add_plugin(NAME csvr SOURCES csvr.cpp)
