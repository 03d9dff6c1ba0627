modmd_add_plugin(NAME lattice SOURCES lattice.cpp)
