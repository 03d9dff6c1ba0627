modmd_add_plugin(NAME granular-temperature SOURCES granular_temperature.cpp)
