modmd_add_plugin(NAME lubachevsky-stillinger SOURCES lubachevsky_stillinger.cpp LIBRARIES fmt::fmt)
