modmd_add_plugin(NAME hertz SOURCES hertz.cpp SIMD)
