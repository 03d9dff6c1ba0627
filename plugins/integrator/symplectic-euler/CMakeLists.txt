modmd_add_plugin(NAME symplectic-euler SOURCES symplectic_euler.cpp)
