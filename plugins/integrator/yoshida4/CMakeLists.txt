modmd_add_plugin(NAME yoshida4 SOURCES yoshida4.cpp)
