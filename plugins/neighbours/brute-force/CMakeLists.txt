modmd_add_plugin(NAME brute-force SOURCES brute_force.cpp)
