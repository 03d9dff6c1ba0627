modmd_add_plugin(NAME nose-hoover SOURCES nose_hoover.cpp)
