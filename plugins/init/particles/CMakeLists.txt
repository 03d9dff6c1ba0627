modmd_add_plugin(NAME particles SOURCES particles.cpp)
