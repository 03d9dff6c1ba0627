modmd_add_plugin(NAME capillary-bridge SOURCES capillary_bridge.cpp SIMD)
