modmd_add_plugin(NAME cell-list SOURCES cell_list.cpp)
