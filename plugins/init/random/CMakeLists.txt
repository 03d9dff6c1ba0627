modmd_add_plugin(NAME random SOURCES random.cpp)
