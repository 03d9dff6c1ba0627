modmd_add_plugin(NAME coordination SOURCES coordination.cpp)
