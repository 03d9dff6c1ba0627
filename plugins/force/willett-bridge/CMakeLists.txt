modmd_add_plugin(NAME willett-bridge SOURCES willett_bridge.cpp SIMD)
