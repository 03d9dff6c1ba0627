modmd_add_plugin(NAME radii SOURCES radii.cpp)
