#pragma once
// The cell list's AVX-512 kernels (candidates, compact encoding, exact rebuild test) carry
// __attribute__((target("avx512f,avx512dq,avx512vl"))) and are chosen at run time when
// cpu_has_avx512() (modmd/parallel.hpp) says the processor has them, so the portable build runs
// everywhere.
#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12 warns about the undefined pass-through operands inside <avx512fintrin.h> itself
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#define MODMD_CELLS_AVX512 1
#else
#define MODMD_CELLS_AVX512 0
#endif
