modmd_add_plugin(NAME lennard-jones SOURCES lennard_jones.cpp SIMD)
