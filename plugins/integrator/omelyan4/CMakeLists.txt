modmd_add_plugin(NAME omelyan4 SOURCES omelyan4.cpp)
