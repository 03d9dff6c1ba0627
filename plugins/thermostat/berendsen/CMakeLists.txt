modmd_add_plugin(NAME berendsen SOURCES berendsen.cpp)
