modmd_add_plugin(NAME packing SOURCES packing.cpp)
