modmd_add_plugin(NAME bridges SOURCES bridges.cpp)
