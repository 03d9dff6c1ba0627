#pragma once
// The pair loop of the pair layer: rows [lo, hi) of a half neighbour list, `width` partners at a
// time, for one evaluator. Everything that varies between evaluations (what is asked for, the
// list's form, uniform radii, the accepted state) is a template parameter, so the loop itself has
// no branch on the configuration; lanes outside the cutoff or past a row's end are masked.
#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "modmd/pair/evaluator.hpp"
#include "modmd/pair/simd.hpp"
#include "modmd/pair_list.hpp"
#include "modmd/vec.hpp"

namespace modmd::pair {

// What one evaluation asks of the loop.
template <bool Energy, bool PerParticle, bool Fused, bool Extras, bool Uniform, bool Compact>
struct Mode {
  static constexpr bool energy = Energy;            // total energy and virial
  static constexpr bool per_particle = PerParticle;  // the pair energy into a per-particle channel
  static constexpr bool fused = Fused;              // accepted state: bonds form and break
  static constexpr bool extras = Extras;            // the evaluator's extra outputs
  static constexpr bool uniform = Uniform;          // one radius for all particles
  static constexpr bool compact = Compact;          // the compact list form
};

// A bond that changed in the loop (the evaluator's event() is called after it, in list order).
struct Change {
  std::uint32_t i, j, ordinal;
  bool formed;
};

// What the loop reads and writes; one copy per thread (the targets are the thread's own).
template <int D, class E>
struct Loop {
  static constexpr int K = coefficients_of<E>(), X = extras_of<E>(), H = history_of<E>();
  const E* e = nullptr;
  // particles
  const double* x = nullptr;
  const double* v = nullptr;
  const double* radius = nullptr;  // the radius field (Mode::uniform: unused)
  double uniform_radius = 0;
  const double* inv_mass = nullptr;
  const std::uint32_t* species = nullptr;  // per particle (coefficients)
  const double* table = nullptr;           // K coefficients per species pair, row-major
  std::uint32_t species_count = 0;
  // list
  const std::uint32_t *offset = nullptr, *image = nullptr, *j = nullptr;
  const std::uint16_t* code = nullptr;
  std::uint32_t* rowbuf = nullptr;  // compact form: two decoded rows of rowcap entries each
  std::size_t rowcap = 0;
  // bonds
  std::uint8_t* on = nullptr;
  std::array<double*, H> history{};
  const std::uint32_t* row_start = nullptr;  // pair ordinal of each row's first pair (compact form)
  // constants
  double rc2 = 0;    // the evaluator's cutoff squared (the default interaction test)
  double safe2 = 1;  // r2 given to lanes past a row's end (a finite, harmless distance)
  std::array<double, D> Lp{}, invL{};  // periodic box lengths and their inverses, 0 on open axes
  // targets
  double* f = nullptr;         // forces, D per particle
  double* channels = nullptr;  // per-particle channels
  std::size_t stride = 0;      // channels per particle
  std::size_t c_energy = 0, c_extra = 0;
  std::vector<Change>* changes = nullptr;
  // sums
  double energy = 0, virial = 0;
};

namespace detail {

inline std::uint32_t ordinal(const std::uint32_t* row_start, const std::uint32_t* offset, std::size_t i, bool compact) {
  return compact ? row_start[i] : offset[i];
}

// One part of a compact row (words [q, q1) of row i) decoded into out; returns the partners.
inline std::uint32_t decode_part(const std::uint16_t* code, std::uint32_t q, std::uint32_t q1, std::size_t i,
                                 std::uint32_t* out) {
  std::uint32_t base = PairList::start(i), n = 0;
#if MODMD_PAIR_AVX512
  // 8 words at a time: the partners before the first escape among them are the base plus each
  // word (the words of a chunk are independent), then the escape (its 32-bit partner moves the
  // base), and the next chunk starts after it. Lanes from the first escape on are stored too and
  // overwritten by what follows; the list keeps 8 spare words at its end, so the load stays inside.
  const __m256i esc = _mm256_set1_epi32(static_cast<std::int16_t>(PairList::escape));
  __m256i bv = _mm256_set1_epi32(static_cast<int>(base));
  while (q < q1) {
    const std::uint32_t cnt = q1 - q < 8 ? q1 - q : 8;
    const __m256i w = _mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(code + q)));
    const unsigned e = _mm256_cmpeq_epi32_mask(w, esc) & ((1u << cnt) - 1u);
    const std::uint32_t take = e ? static_cast<std::uint32_t>(__builtin_ctz(e)) : cnt;
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + n), _mm256_add_epi32(bv, w));
    q += take;
    n += take;
    if (e) {
      out[n++] = PairList::decode(code, q, base);  // (q advances by 3, base moves)
      bv = _mm256_set1_epi32(static_cast<int>(base));
    }
  }
#else
  while (q < q1) out[n++] = PairList::decode(code, q, base);
#endif
  return n;
}
// Row r of the compact form into b: its plain part, then from `split` on the part across a face,
// then `width` entries of r itself (the lanes past the row's end).
inline void decode_row(const std::uint16_t* code, const std::uint32_t* offset, const std::uint32_t* image,
                       std::size_t r, std::uint32_t* b, std::uint32_t& split, std::uint32_t& total) {
  split = decode_part(code, offset[r], image[r], r, b);
  total = split + decode_part(code, image[r], offset[r + 1], r, b + split);
  for (int l = 0; l < width; ++l) b[total + static_cast<std::uint32_t>(l)] = static_cast<std::uint32_t>(r);
}

// Stores lanes [0, n) of v at p (the lanes past them belong to other rows, maybe other threads).
inline void store_first(double* p, const real& v, unsigned n) {
  if (n >= unsigned(width)) {
    v.store_unaligned(p);
    return;
  }
  const auto a = lanes(v);
  for (unsigned l = 0; l < n; ++l) p[l] = a[l];
}

}  // namespace detail

// Rows [lo, hi) into the loop's targets.
template <int D, class E, class M>
void rows(Loop<D, E>& k, std::size_t lo, std::size_t hi) {
  using P = PairOf<real, D, E>;
  constexpr unsigned in = inputs_of<E>();
  constexpr int K = Loop<D, E>::K, X = Loop<D, E>::X, H = Loop<D, E>::H;
  constexpr bool bonded = bonded_of<E>();
  constexpr bool noncentral = noncentral_of<E>();
  const E& e = *k.e;
  const real rc2(k.rc2), safe2(k.safe2), zero(0.0), half(0.5);
  std::array<real, D> Lp, invL;
  for (int a = 0; a < D; ++a) Lp[a] = real(k.Lp[a]), invL[a] = real(k.invL[a]);
  const real c85(8.5), c8(8.0);
  real en = zero, vir = zero;
  // compact form: row i + 1 is decoded before row i is computed, so that the decoding's vector
  // stores are done before the chunk loop reads their lanes as scalars
  std::uint32_t* const buf[2] = {k.rowbuf, k.rowbuf + k.rowcap};
  std::uint32_t split_of[2] = {0, 0}, total_of[2] = {0, 0};
  if constexpr (M::compact)
    if (lo < hi) detail::decode_row(k.code, k.offset, k.image, lo, buf[lo & 1], split_of[lo & 1], total_of[lo & 1]);
  alignas(64) std::uint32_t tail[2 * width];  // the plain form's last chunk of a row, padded
  for (std::size_t i = lo; i < hi; ++i) {
    std::array<real, D> xi, vi;
    for (int a = 0; a < D; ++a) xi[a] = real(k.x[D * i + a]);
    if constexpr (in & velocity)
      for (int a = 0; a < D; ++a) vi[a] = real(k.v[D * i + a]);
    real Ri = zero, mi = zero;
    if constexpr (in & radius) Ri = real(M::uniform ? k.uniform_radius : k.radius[i]);
    if constexpr (in & mass) mi = real(k.inv_mass[i]);
    std::array<real, D> fi;
    fi.fill(zero);
    std::array<real, X> xi_acc;
    xi_acc.fill(zero);
    real ui = zero;
    const std::uint32_t* partners;
    std::uint32_t split, total;
    if constexpr (M::compact) {
      if (i + 1 < hi)
        detail::decode_row(k.code, k.offset, k.image, i + 1, buf[(i + 1) & 1], split_of[(i + 1) & 1],
                           total_of[(i + 1) & 1]);
      partners = buf[i & 1];
      split = split_of[i & 1];
      total = total_of[i & 1];
    } else {
      partners = k.j + k.offset[i];
      split = k.image[i] - k.offset[i];
      total = k.offset[i + 1] - k.offset[i];
    }
    [[maybe_unused]] const std::uint32_t ord0 = detail::ordinal(k.row_start, k.offset, i, M::compact);
    for (std::uint32_t q = 0; q < total; q += width) {
      const unsigned n = std::min<std::uint32_t>(width, total - q);
      const std::uint32_t* jl = partners + q;
      if (!M::compact && n < unsigned(width)) {  // (the compact buffer is padded already)
        for (unsigned l = 0; l < unsigned(width); ++l) tail[l] = l < n ? jl[l] : static_cast<std::uint32_t>(i);
        jl = tail;
      }
      const mask valid = first(n);
      P p;
      std::array<real, D> xj;
      load_vectors<D>(k.x, jl, xj);
      for (int a = 0; a < D; ++a) p.d[a] = xi[a] - xj[a];
      if (q + width > split)  // the chunk reaches the partners across a periodic face
        for (int a = 0; a < D; ++a)
          p.d[a] = p.d[a] - Lp[a] * (xsimd::trunc(p.d[a] * invL[a] + c85) - c8);
      real r2 = p.d[0] * p.d[0];
      for (int a = 1; a < D; ++a) r2 = r2 + p.d[a] * p.d[a];
      p.r2 = select(valid, r2, safe2);
      if constexpr (in & velocity) {
        std::array<real, D> vj;
        load_vectors<D>(k.v, jl, vj);
        for (int a = 0; a < D; ++a) p.dv[a] = vi[a] - vj[a];
      }
      if constexpr (in & radius) {
        p.radius_i = Ri;
        p.radius_j = M::uniform ? Ri : gather(k.radius, jl);
      }
      if constexpr (in & mass) {
        p.inv_mass_i = mi;
        p.inv_mass_j = gather(k.inv_mass, jl);
      }
      if constexpr (K > 0) {
        alignas(64) std::uint32_t idx[width];
        const std::uint32_t si = k.species[i] * k.species_count;
        for (int l = 0; l < width; ++l) idx[l] = (si + k.species[jl[l]]) * static_cast<std::uint32_t>(K);
        for (int c = 0; c < K; ++c) p.c[c] = gather(k.table + c, idx);
      }
      [[maybe_unused]] const std::uint32_t ord = ord0 + q;
      if constexpr (bonded) {
        const mask old = from_bits(bits_of_bytes(k.on + ord)) & valid;
        p.bonded = old;
        for (int h = 0; h < H; ++h) p.history[h] = real::load_unaligned(k.history[h] + ord);
        if constexpr (M::fused) {
          const mask now = e.bond(p) & valid;
          const unsigned formed = bits(now);
          if (const unsigned changed = formed ^ bits(old)) {  // (xsimd 8.1's ^ of AVX-512 masks is an or)
            for (unsigned l = 0; l < n; ++l)
              if ((changed >> l) & 1u) {
                k.on[ord + l] = static_cast<std::uint8_t>((formed >> l) & 1u);
                k.changes->push_back({static_cast<std::uint32_t>(i), jl[l], ord + l, ((formed >> l) & 1u) != 0});
              }
          }
          p.bonded = now;
          for (int h = 0; h < H; ++h) detail::store_first(k.history[h] + ord, select(now, p.history[h], zero), n);
        }
      }
      mask m = valid;
      if constexpr (requires { e.interacts(p); }) m = m & e.interacts(p);
      else m = m & (p.r2 < rc2);
      if (none(m)) continue;
      e(p);
      const real fr = select(m, p.force, zero);
      std::array<real, D> g;
      for (int a = 0; a < D; ++a) g[a] = fr * p.d[a];
      if constexpr (noncentral)
        for (int a = 0; a < D; ++a) g[a] = g[a] + select(m, p.fv[a], zero);
      for (int a = 0; a < D; ++a) fi[a] = fi[a] + g[a];
      add_vectors<D, true>(k.f, jl, g);
      if constexpr (M::energy) {
        en = en + select(m, p.energy, zero);
        if constexpr (noncentral) {
          real w = g[0] * p.d[0];
          for (int a = 1; a < D; ++a) w = w + g[a] * p.d[a];
          vir = vir + w;
        } else {
          vir = vir + fr * p.r2;
        }
      }
      if constexpr (M::per_particle) {
        const real u = select(m, half * p.energy, zero);
        ui = ui + u;
        add_scalars(k.channels, k.stride, k.c_energy, jl, u);
      }
      if constexpr (M::extras)
        for (int c = 0; c < X; ++c) {
          xi_acc[c] = xi_acc[c] + select(m, p.extra_i[c], zero);
          add_scalars(k.channels, k.stride, k.c_extra + static_cast<std::size_t>(c), jl, select(m, p.extra_j[c], zero));
        }
    }
    for (int a = 0; a < D; ++a) k.f[D * i + a] += sum(fi[a]);
    if constexpr (M::per_particle) k.channels[k.stride * i + k.c_energy] += sum(ui);
    if constexpr (M::extras)
      for (int c = 0; c < X; ++c) k.channels[k.stride * i + k.c_extra + static_cast<std::size_t>(c)] += sum(xi_acc[c]);
  }
  if constexpr (M::energy) {
    k.energy += sum(en);
    k.virial += sum(vir);
  }
}

}  // namespace modmd::pair
