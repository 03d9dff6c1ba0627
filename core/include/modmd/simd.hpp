#pragma once
// AVX-512 building blocks shared by the pair kernels of plugins (docs/performance.md). Every
// function carries the target attribute and is always inlined into a kernel with the same
// attribute; call them only after cpu_has_avx512() (parallel.hpp) said yes.
#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12 warns about the undefined pass-through operands inside <avx512fintrin.h> itself
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

#include <cstdint>

#define MODMD_AVX512 1
#define MODMD_AVX512_TARGET __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) inline

namespace modmd::avx512 {

// Offsets 3j of the partners q, q + 1, ... of a half-list row with cnt <= 8 of them left; spare
// lanes repeat lane 0 (they are masked by the caller).
inline void partner_offsets(const std::uint32_t* jq, std::uint32_t cnt, std::uint32_t (&jl)[8]) {
  if (cnt >= 8) {
    for (int l = 0; l < 8; ++l) jl[l] = 3 * jq[l];
  } else {
    for (std::uint32_t l = 0; l < 8; ++l) jl[l] = 3 * jq[l < cnt ? l : 0];
  }
}

// (x, y, z) of particles at offsets a and b as [xa ya za 0 | xb yb zb 0]; the masked loads never
// touch the double after z (the last particle has none).
MODMD_AVX512_TARGET __m512d pack(const double* X, std::uint32_t a, std::uint32_t b) {
  return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_maskz_loadu_pd(0x7, X + a)),
                            _mm256_maskz_loadu_pd(0x7, X + b), 1);
}
// Lanes 0 1 8 9 4 5 12 13 and 2 3 10 11 6 7 14 15 of two registers: the transpose's last step.
MODMD_AVX512_TARGET __m512i sel_a() { return _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0); }
MODMD_AVX512_TARGET __m512i sel_b() { return _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2); }

// The positions of the 8 partners (offsets jl into X = x0 y0 z0 x1 ...) as x, y, z vectors:
// one masked 256-bit load each and a transpose (cheaper than three gathers).
MODMD_AVX512_TARGET void load_xyz(const double* X, const std::uint32_t (&jl)[8], __m512d& x, __m512d& y,
                                  __m512d& z) {
  const __m512d a0 = pack(X, jl[0], jl[4]), a1 = pack(X, jl[1], jl[5]), a2 = pack(X, jl[2], jl[6]),
                a3 = pack(X, jl[3], jl[7]);
  const __m512d t0 = _mm512_unpacklo_pd(a0, a1), t1 = _mm512_unpackhi_pd(a0, a1);  // x0 x1 z0 z1 x4 x5 z4 z5; y..
  const __m512d t2 = _mm512_unpacklo_pd(a2, a3), t3 = _mm512_unpackhi_pd(a2, a3);
  x = _mm512_permutex2var_pd(t0, sel_a(), t2);
  y = _mm512_permutex2var_pd(t1, sel_a(), t3);
  z = _mm512_permutex2var_pd(t0, sel_b(), t2);
}

// F[jl[l] .. + 2] -= (gx, gy, gz)[l] for every lane: the reverse transpose, then per partner a
// 128-bit load-subtract-store of (x, y) and a 64-bit one of z (the 8 offsets must be distinct:
// one row of a half list; spare lanes may repeat one, with g = 0 there). Lanes outside c carry
// g = 0 (the kernels zero their force) and are written back unchanged: no mask. Exact-size
// accesses, because a partner's 32-byte window (one masked 256-bit load and store per
// partner, the first version) covers the next particle's x: with neighbouring particles in
// neighbouring lanes, as in a list of cell-sorted particles, every such load waited for the
// previous lane's store to retire (10^6 atoms re-sorted by cell: 26 s against 22 unsorted,
// now equal; docs/performance.md).
MODMD_AVX512_TARGET void subtract_xyz(double* F, const std::uint32_t (&jl)[8], __m512d gx, __m512d gy, __m512d gz) {
  const __m512d zero = _mm512_setzero_pd();
  const __m512d u0 = _mm512_permutex2var_pd(gx, sel_a(), gz), u2 = _mm512_permutex2var_pd(gx, sel_b(), gz);
  const __m512d v1 = _mm512_permutex2var_pd(gy, sel_a(), zero), v3 = _mm512_permutex2var_pd(gy, sel_b(), zero);
  const __m512d b0 = _mm512_unpacklo_pd(u0, v1), b1 = _mm512_unpackhi_pd(u0, v1);  // lanes 0|4, 1|5
  const __m512d b2 = _mm512_unpacklo_pd(u2, v3), b3 = _mm512_unpackhi_pd(u2, v3);  // lanes 2|6, 3|7
  const __m256d g[8] = {_mm512_castpd512_pd256(b0),    _mm512_castpd512_pd256(b1),    _mm512_castpd512_pd256(b2),
                        _mm512_castpd512_pd256(b3),    _mm512_extractf64x4_pd(b0, 1), _mm512_extractf64x4_pd(b1, 1),
                        _mm512_extractf64x4_pd(b2, 1), _mm512_extractf64x4_pd(b3, 1)};
  for (int l = 0; l < 8; ++l) {
    double* p = F + jl[l];
    _mm_storeu_pd(p, _mm_sub_pd(_mm_loadu_pd(p), _mm256_castpd256_pd128(g[l])));
    _mm_store_sd(p + 2, _mm_sub_sd(_mm_load_sd(p + 2), _mm256_extractf128_pd(g[l], 1)));
  }
}

}  // namespace modmd::avx512
#else
#define MODMD_AVX512 0
#endif
