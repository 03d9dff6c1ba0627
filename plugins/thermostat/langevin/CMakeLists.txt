modmd_add_plugin(NAME langevin SOURCES langevin.cpp)
