modmd_add_plugin(NAME hertz-mindlin SOURCES hertz_mindlin.cpp)
