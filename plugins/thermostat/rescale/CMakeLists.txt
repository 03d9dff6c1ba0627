modmd_add_plugin(NAME rescale SOURCES rescale.cpp)
