modmd_add_plugin(NAME gravity SOURCES gravity.cpp)
