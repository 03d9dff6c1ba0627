modmd_add_plugin(NAME soft-compress SOURCES soft_compress.cpp LIBRARIES fmt::fmt)
