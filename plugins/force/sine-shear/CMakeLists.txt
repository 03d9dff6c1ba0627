modmd_add_plugin(NAME sine-shear SOURCES sine_shear.cpp)
