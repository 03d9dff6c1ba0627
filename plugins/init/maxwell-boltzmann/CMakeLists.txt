modmd_add_plugin(NAME maxwell-boltzmann SOURCES maxwell_boltzmann.cpp)
