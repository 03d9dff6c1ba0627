modmd_add_plugin(NAME drift-removal SOURCES drift_removal.cpp)
