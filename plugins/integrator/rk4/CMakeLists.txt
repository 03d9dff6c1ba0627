modmd_add_plugin(NAME rk4 SOURCES rk4.cpp)
