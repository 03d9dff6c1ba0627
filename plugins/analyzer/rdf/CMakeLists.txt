modmd_add_plugin(NAME rdf SOURCES rdf.cpp)
