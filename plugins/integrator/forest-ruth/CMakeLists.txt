modmd_add_plugin(NAME forest-ruth SOURCES forest_ruth.cpp)
