modmd_add_plugin(NAME thermo SOURCES thermo.cpp)
