modmd_add_plugin(NAME velocity-verlet SOURCES velocity_verlet.cpp)
