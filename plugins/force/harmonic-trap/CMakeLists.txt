modmd_add_plugin(NAME harmonic-trap SOURCES harmonic_trap.cpp)
