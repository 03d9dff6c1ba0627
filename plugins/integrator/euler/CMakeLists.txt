modmd_add_plugin(NAME euler SOURCES euler.cpp)
