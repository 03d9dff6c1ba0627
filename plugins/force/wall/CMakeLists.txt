modmd_add_plugin(NAME wall SOURCES wall.cpp)
