modmd_add_plugin(NAME msd SOURCES msd.cpp)
