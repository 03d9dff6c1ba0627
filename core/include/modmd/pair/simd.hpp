#pragma once
// The SIMD number type of the pair layer and the loads and stores its kernels need.
//
// A pair-force plugin is compiled once per x86-64 instruction-set level (modmd_add_plugin(...
// SIMD), docs/writing-plugins.md) and the registry loads the widest build the processor runs; so
// within one build the vector width is a compile-time constant. `real` is xsimd's batch of
// doubles for the level the file is compiled for: 2 lanes (SSE2, the portable build), 4 (AVX2 +
// FMA, x86-64-v3) or 8 (AVX-512, x86-64-v4). Evaluators are written once, generic over `double`
// and `real`, with the operators and the functions below; the same source is then the scalar and
// the vector code.
//
// The only intrinsics of the layer are here: the AVX-512 transposes that load 8 partners' (x, y, z)
// with one 256-bit load each instead of 24 scalar loads, and their reverse for Newton's third law.
// Other levels build vectors from scalars, which the compiler turns into inserts.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#if defined(__GNUC__) && !defined(__clang__)
// GCC 12 warns about the undefined pass-through operands inside <avx512fintrin.h> itself
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <xsimd/xsimd.hpp>

#if defined(__AVX512F__) && defined(__AVX512DQ__) && defined(__AVX512VL__)
#include <immintrin.h>
#define MODMD_PAIR_AVX512 1
#else
#define MODMD_PAIR_AVX512 0
#endif
#if defined(__AVX__) || defined(__SSE2__)
#include <immintrin.h>
#endif

namespace modmd::pair {

using real = xsimd::batch<double>;
using mask = real::batch_bool_type;
inline constexpr int width = static_cast<int>(real::size);

// The mask type that goes with a number type: bool for double, mask for real.
template <class T>
struct lanes_of {
  using mask_type = bool;
};
template <>
struct lanes_of<real> {
  using mask_type = mask;
};
template <class T>
using mask_of = typename lanes_of<T>::mask_type;

// ---- functions for evaluators: the same call for double and real -----------------------------
using xsimd::abs;
using xsimd::atan;
using xsimd::cbrt;
using xsimd::cos;
using xsimd::log;
using xsimd::max;
using xsimd::min;
using xsimd::pow;
using xsimd::sin;
using xsimd::sqrt;
using xsimd::tanh;
// e^x within 2 ulp. At AVX-512 without a division: x = (16 k + j) ln2 / 16 + r with |r| <=
// ln2 / 32, e^x = 2^k 2^(j/16) e^r, 2^(j/16) from a 16-entry table held in two registers (one
// permute), e^r by its Taylor polynomial to r^7 (the next term is below 2^-60), 2^k by scalef
// (which also gives 0 and inf at the ends). xsimd's exp, which the other levels use, divides
// once per call; at AVX-512 this one takes a third less time in a pair loop.
inline double exp(double x) { return std::exp(x); }
inline real exp(const real& x) {
#if MODMD_PAIR_AVX512
  // ln2 / 16 = ln2_hi + ln2_lo, ln2_hi with 28 significant bits: k ln2_hi is exact for the
  // |k| < 2^14 of the doubles' range
  constexpr double ln2_16 = 0.6931471805599453094172321 / 16, ln2_hi = 0.04332169867120683,
                   ln2_lo = 1.1378974990650914e-10;
  alignas(64) static constexpr double table[16] = {
      1.0,                    1.04427378242741384032, 1.09050773266525765921, 1.13878863475669165370,
      1.18920711500272106672, 1.24185781207348404859, 1.29683955465100966593, 1.35425554693689272830,
      1.41421356237309504880, 1.47682614593949931139, 1.54221082540794082361, 1.61049033194925430818,
      1.68179283050742908606, 1.75625216037329948311, 1.83400808640934246349, 1.91520656139714729387};
  const __m512d k = _mm512_roundscale_pd(_mm512_mul_pd(x, _mm512_set1_pd(1.0 / ln2_16)),
                                         _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m512d r = _mm512_fnmadd_pd(k, _mm512_set1_pd(ln2_lo), _mm512_fnmadd_pd(k, _mm512_set1_pd(ln2_hi), x));
  // q = e^r - 1 = r (1 + r/2 + ... + r^6/7!), Estrin's scheme (3 levels instead of 7)
  const __m512d r2 = _mm512_mul_pd(r, r), r4 = _mm512_mul_pd(r2, r2);
  const __m512d a = _mm512_fmadd_pd(r, _mm512_set1_pd(0.5), _mm512_set1_pd(1.0));
  const __m512d b = _mm512_fmadd_pd(r, _mm512_set1_pd(1.0 / 24), _mm512_set1_pd(1.0 / 6));
  const __m512d c = _mm512_fmadd_pd(r, _mm512_set1_pd(1.0 / 720), _mm512_set1_pd(1.0 / 120));
  const __m512d h = _mm512_fmadd_pd(r2, _mm512_set1_pd(1.0 / 5040), c);
  const __m512d q = _mm512_mul_pd(r, _mm512_fmadd_pd(r4, h, _mm512_fmadd_pd(r2, b, a)));
  const __m512i ki = _mm512_cvtpd_epi64(k);
  const __m512d t = _mm512_permutex2var_pd(_mm512_load_pd(table), _mm512_and_si512(ki, _mm512_set1_epi64(15)),
                                           _mm512_load_pd(table + 8));
  const __m512d e = _mm512_scalef_pd(_mm512_fmadd_pd(t, q, t), _mm512_cvtepi64_pd(_mm512_srai_epi64(ki, 4)));
  // beyond the range of doubles (and at +-inf, where r is not a number): the limits
  return xsimd::select(x > real(709.8), real(HUGE_VAL), xsimd::select(x < real(-745.2), real(0.0), real(e)));
#else
  return xsimd::exp(x);
#endif
}
inline double select(bool c, double a, double b) { return c ? a : b; }
inline real select(const mask& c, const real& a, const real& b) { return xsimd::select(c, a, b); }
inline real select(const mask& c, double a, const real& b) { return xsimd::select(c, real(a), b); }
inline real select(const mask& c, const real& a, double b) { return xsimd::select(c, a, real(b)); }
inline real select(const mask& c, double a, double b) { return xsimd::select(c, real(a), real(b)); }
inline bool any(bool c) { return c; }
inline bool any(const mask& c) { return xsimd::any(c); }
inline bool none(bool c) { return !c; }
inline bool none(const mask& c) { return xsimd::none(c); }
// Lane by lane c ? a : b for masks.
inline bool select_mask(bool c, bool a, bool b) { return c ? a : b; }
inline mask select_mask(const mask& c, const mask& a, const mask& b) { return (c & a) | ((!c) & b); }

// ---- masks as bit sets (lane l = bit l) ------------------------------------------------------
inline unsigned bits(const mask& m) {
#if MODMD_PAIR_AVX512
  return static_cast<unsigned>(static_cast<__mmask8>(m));
#elif defined(__AVX__)
  return static_cast<unsigned>(_mm256_movemask_pd(static_cast<__m256d>(m)));
#else
  return static_cast<unsigned>(_mm_movemask_pd(static_cast<__m128d>(m)));
#endif
}
inline mask from_bits(unsigned b) {
#if MODMD_PAIR_AVX512
  return mask(static_cast<__mmask8>(b));
#else
  alignas(64) std::array<bool, width> on{};
  for (int l = 0; l < width; ++l) on[static_cast<std::size_t>(l)] = (b >> l) & 1u;
  return mask::load_aligned(on.data());
#endif
}
// The first n lanes.
inline mask first(unsigned n) { return from_bits(n >= unsigned(width) ? (1u << width) - 1u : (1u << n) - 1u); }
// Bytes b[0..width) that are 0 or 1, as a bit set (the history flags of a chunk of pairs).
inline unsigned bits_of_bytes(const std::uint8_t* b) {
  std::uint64_t w = 0;
  std::memcpy(&w, b, static_cast<std::size_t>(width));
  // bit 0 of byte l to bit l: the multiplication gathers them in the top byte
  return static_cast<unsigned>(((w & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56) &
         ((1u << width) - 1u);
}

// ---- partner data: lane l of a chunk is partner j[l] ------------------------------------------
// A vector from per-partner scalars a[j[l]].
inline real gather(const double* a, const std::uint32_t* j) {
  alignas(64) std::array<double, width> v;
  for (int l = 0; l < width; ++l) v[static_cast<std::size_t>(l)] = a[j[l]];
  return real::load_aligned(v.data());
}
// The lanes of a vector.
inline std::array<double, width> lanes(const real& v) {
  alignas(64) std::array<double, width> a;
  v.store_aligned(a.data());
  return a;
}

#if MODMD_PAIR_AVX512
namespace avx512 {
#define MODMD_PAIR_INLINE __attribute__((always_inline)) inline
// (x, y, z) of particles at offsets a and b as [xa ya za 0 | xb yb zb 0]; the masked loads never
// touch the double after z (the last particle has none).
MODMD_PAIR_INLINE __m512d pack(const double* X, std::uint32_t a, std::uint32_t b) {
  return _mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_maskz_loadu_pd(0x7, X + a)),
                            _mm256_maskz_loadu_pd(0x7, X + b), 1);
}
// Lanes 0 1 8 9 4 5 12 13 and 2 3 10 11 6 7 14 15 of two registers: the transpose's last step.
MODMD_PAIR_INLINE __m512i sel_a() { return _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0); }
MODMD_PAIR_INLINE __m512i sel_b() { return _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2); }
// The 8 partners' (x, y, z) from X = x0 y0 z0 x1 ...: one masked 256-bit load each and a
// transpose (cheaper than three gathers).
MODMD_PAIR_INLINE void load_xyz(const double* X, const std::uint32_t* j, real& x, real& y, real& z) {
  const __m512d a0 = pack(X, 3 * j[0], 3 * j[4]), a1 = pack(X, 3 * j[1], 3 * j[5]),
                a2 = pack(X, 3 * j[2], 3 * j[6]), a3 = pack(X, 3 * j[3], 3 * j[7]);
  const __m512d t0 = _mm512_unpacklo_pd(a0, a1), t1 = _mm512_unpackhi_pd(a0, a1);
  const __m512d t2 = _mm512_unpacklo_pd(a2, a3), t3 = _mm512_unpackhi_pd(a2, a3);
  x = _mm512_permutex2var_pd(t0, sel_a(), t2);
  y = _mm512_permutex2var_pd(t1, sel_a(), t3);
  z = _mm512_permutex2var_pd(t0, sel_b(), t2);
}
// F[j[l]] += s * (gx, gy, gz)[l] (s = +1 or -1), where the lanes set in `lanes` carry what is
// added and the others zero. A sparse chunk (at most 4 such lanes: a short row, few pairs within
// the cutoff) writes only those lanes, component by component; the others would cost a
// read-modify-write each, and spare lanes that repeat one particle would wait on each other's
// stores. A dense chunk writes every lane, without a branch per lane: the reverse transpose,
// then per partner a 128-bit load-add-store of (x, y) and a 64-bit one of z. The partners must
// be distinct (spare lanes may repeat one with zero there). Exact-size accesses:
// a 32-byte window per partner would cover the next particle's x, and with neighbouring particles
// in neighbouring lanes every load would wait for the previous lane's store.
template <bool Subtract>
MODMD_PAIR_INLINE void add_xyz(double* F, const std::uint32_t* j, unsigned lanes, const real& gx, const real& gy,
                               const real& gz) {
  if (__builtin_popcount(lanes) <= 4) {  // few lanes: component by component, without the transpose
    alignas(64) double bx[8], by[8], bz[8];
    gx.store_aligned(bx);
    gy.store_aligned(by);
    gz.store_aligned(bz);
    for (unsigned b = lanes; b; b &= b - 1) {
      const unsigned l = static_cast<unsigned>(__builtin_ctz(b));
      double* p = F + 3 * j[l];
      if constexpr (Subtract) p[0] -= bx[l], p[1] -= by[l], p[2] -= bz[l];
      else p[0] += bx[l], p[1] += by[l], p[2] += bz[l];
    }
    return;
  }
  const __m512d zero = _mm512_setzero_pd();
  const __m512d u0 = _mm512_permutex2var_pd(gx, sel_a(), gz), u2 = _mm512_permutex2var_pd(gx, sel_b(), gz);
  const __m512d v1 = _mm512_permutex2var_pd(gy, sel_a(), zero), v3 = _mm512_permutex2var_pd(gy, sel_b(), zero);
  const __m512d b0 = _mm512_unpacklo_pd(u0, v1), b1 = _mm512_unpackhi_pd(u0, v1);
  const __m512d b2 = _mm512_unpacklo_pd(u2, v3), b3 = _mm512_unpackhi_pd(u2, v3);
  // lane l's (x, y, z, 0) at g + 4 l
  const __m256d g[8] = {_mm512_castpd512_pd256(b0),    _mm512_castpd512_pd256(b1),    _mm512_castpd512_pd256(b2),
                        _mm512_castpd512_pd256(b3),    _mm512_extractf64x4_pd(b0, 1), _mm512_extractf64x4_pd(b1, 1),
                        _mm512_extractf64x4_pd(b2, 1), _mm512_extractf64x4_pd(b3, 1)};
  for (int l = 0; l < 8; ++l) {  // every lane (g = 0 where nothing is added): no branch per lane
    double* p = F + 3 * j[l];
    const __m128d xy = _mm256_castpd256_pd128(g[l]), zz = _mm256_extractf128_pd(g[l], 1);
    if constexpr (Subtract) {
      _mm_storeu_pd(p, _mm_sub_pd(_mm_loadu_pd(p), xy));
      _mm_store_sd(p + 2, _mm_sub_sd(_mm_load_sd(p + 2), zz));
    } else {
      _mm_storeu_pd(p, _mm_add_pd(_mm_loadu_pd(p), xy));
      _mm_store_sd(p + 2, _mm_add_sd(_mm_load_sd(p + 2), zz));
    }
  }
}
#undef MODMD_PAIR_INLINE
}  // namespace avx512
#endif

// The partners' vectors a[j[l]] (a: D-vectors x0 y0 z0 x1 ...) as D vectors of lanes.
template <int D>
inline void load_vectors(const double* a, const std::uint32_t* j, std::array<real, D>& out) {
#if MODMD_PAIR_AVX512
  if constexpr (D == 3) {
    avx512::load_xyz(a, j, out[0], out[1], out[2]);
    return;
  }
#endif
  for (int k = 0; k < D; ++k) {
    alignas(64) std::array<double, width> v;
    for (int l = 0; l < width; ++l) v[static_cast<std::size_t>(l)] = a[D * j[l] + k];
    out[static_cast<std::size_t>(k)] = real::load_aligned(v.data());
  }
}
// a[j[l]] -= g[l] (Subtract) or += g[l] for the D-vectors, where the lanes set in `lanes` carry
// what is added and the others zero; sparse and dense chunks as in add_xyz.
template <int D, bool Subtract = true>
inline void add_vectors(double* a, const std::uint32_t* j, unsigned lanes, const std::array<real, D>& g) {
#if MODMD_PAIR_AVX512
  if constexpr (D == 3) {
    avx512::add_xyz<Subtract>(a, j, lanes, g[0], g[1], g[2]);
    return;
  }
#endif
  alignas(64) std::array<std::array<double, width>, D> v;
  for (int k = 0; k < D; ++k) g[static_cast<std::size_t>(k)].store_aligned(v[static_cast<std::size_t>(k)].data());
  const auto add = [&](unsigned l) {
    for (int k = 0; k < D; ++k) {
      double& t = a[D * j[l] + k];
      if constexpr (Subtract) t -= v[static_cast<std::size_t>(k)][l];
      else t += v[static_cast<std::size_t>(k)][l];
    }
  };
  if (2 * __builtin_popcount(lanes) <= width) {  // sparse: the lanes that carry something
    for (unsigned b = lanes; b; b &= b - 1) add(static_cast<unsigned>(__builtin_ctz(b)));
  } else {  // dense: every lane, no branch per lane
    for (unsigned l = 0; l < unsigned(width); ++l) add(l);
  }
}
// a[stride j[l] + c] += g[l] for the lanes l set in `which` (per-particle channels).
inline void add_scalars(double* a, std::size_t stride, std::size_t c, const std::uint32_t* j, unsigned which,
                        const real& g) {
  const auto v = lanes(g);
  for (unsigned b = which; b; b &= b - 1) {
    const unsigned l = static_cast<unsigned>(__builtin_ctz(b));
    a[stride * j[l] + c] += v[l];
  }
}
// The sum of the lanes.
inline double sum(const real& v) { return xsimd::hadd(v); }
inline double sum(double v) { return v; }

}  // namespace modmd::pair
