modmd_add_plugin(NAME leapfrog SOURCES leapfrog.cpp)
