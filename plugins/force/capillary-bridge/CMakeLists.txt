modmd_add_plugin(NAME capillary-bridge SOURCES capillary_bridge.cpp)
# The AVX-512 kernel repeats the scalar code's operations exactly (the bridge decisions must be
# the same bit for bit): no contraction of a * b + c into FMA in either path.
target_compile_options(modmd-plugin-capillary-bridge PRIVATE -ffp-contract=off)
