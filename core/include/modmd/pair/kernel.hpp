#pragma once
// The pair loop of the pair layer: rows [lo, hi) of a half neighbour list, `width` pairs at a
// time, for one evaluator. Everything that varies between evaluations (what is asked for, the
// list's form, uniform radii, the accepted state) is a template parameter, so the loop itself has
// no branch on the configuration; lanes outside the cutoff or past the end are masked.
// Two traversals: by rows (a chunk holds partners of one particle i, whose values are broadcast
// and whose force is summed in the lanes: long rows, e.g. liquids) and by entries (a chunk holds
// 8 consecutive list entries, whatever their rows, with i loaded per lane like j: short rows,
// e.g. grains in contact, where a row would leave most lanes of its chunk empty).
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
  const double* w = nullptr;  // angular velocities (Input angular_velocity)
  const std::uint32_t* species = nullptr;  // per particle (coefficients)
  const double* table = nullptr;           // K coefficients per species pair, row-major
  std::uint32_t species_count = 0;
  // list
  const std::uint32_t *offset = nullptr, *image = nullptr, *j = nullptr;
  const std::uint16_t* code = nullptr;
  const std::uint32_t* row_of = nullptr;  // plain form: each entry's row (the traversal by entries), or null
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

// A chunk's last, partial lanes: src[0, n), then `spare` up to width (a particle whose lanes are
// masked), into out.
inline void pad_lanes(const std::uint32_t* src, unsigned n, std::uint32_t spare, std::uint32_t* out) {
  for (unsigned l = 0; l < unsigned(width); ++l) out[l] = l < n ? src[l] : spare;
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

// One pair in scalar arithmetic, as the loop treats each lane: at an accepted state (`accepted`)
// a bonded evaluator's bond() first; then, if the pair interacts, the evaluator's force and
// energy (else both zero). Returns whether it interacts. The scalar reference of the layer's
// lanes, and the proof that an evaluator is generic: PairForce instantiates it for every
// evaluator.
template <int D, class E>
bool evaluate_scalar(const E& e, PairOf<double, D, E>& p, bool accepted) {
  if constexpr (bonded_of<E>())
    if (accepted) p.bonded = e.bond(p);
  bool m;
  if constexpr (requires { e.interacts(p); }) m = e.interacts(p);
  else m = p.r2 < e.cutoff() * e.cutoff();
  if (!m) {
    p.force = p.energy = 0.0;
    return false;
  }
  e(p);
  return true;
}

#define MODMD_PAIR_INLINE __attribute__((always_inline)) inline

// The loop over rows [lo, hi) for one evaluator and one Mode, in the steps a chunk of `width`
// partners goes through: its partners, the pair data, the bonds (accepted states), the mask of
// interacting lanes, the evaluator, the sums. All of it is inlined into run().
template <int D, class E, class M>
class RowLoop {
  using P = PairOf<real, D, E>;
  static constexpr unsigned in = inputs_of<E>();
  static constexpr int K = Loop<D, E>::K, X = Loop<D, E>::X, H = Loop<D, E>::H;
  static constexpr int W = fields::rotational<D>;
  // One row: particle i's values broadcast to every lane, its sums, where its partners are. A
  // local of run(), so that the compiler keeps it in registers (as a member of the loop, every
  // store of a partner's force could change it, and it would go through memory).
  struct Row {
    std::size_t i;
    std::array<real, D> xi, vi, fi;
    std::array<real, X> xacc;
    std::array<real, W> wi;
    real Ri, mi, ui;
    const std::uint32_t* partners;
    std::uint32_t split, total, ord0;
  };

 public:
  explicit RowLoop(Loop<D, E>& k) : k_(k), e_(*k.e), rc2_(k.rc2), safe2_(k.safe2) {
    for (int a = 0; a < D; ++a) Lp_[a] = real(k.Lp[a]), invL_[a] = real(k.invL[a]);
  }

  void run(std::size_t lo, std::size_t hi) {
    if constexpr (!M::compact)
      if (k_.row_of) return run_by_entries(k_.offset[lo], k_.offset[hi]);
    run_by_rows(lo, hi);
  }

 private:
  void run_by_rows(std::size_t lo, std::size_t hi) {
    if constexpr (M::compact)
      if (lo < hi) decode(lo);
    for (std::size_t i = lo; i < hi; ++i) {
      if constexpr (M::compact)
        if (i + 1 < hi) decode(i + 1);  // before row i: its vector stores are done when row i + 1 reads them
      Row r;
      begin_row(r, i);
      std::uint32_t q = 0;
      for (; q + 2 * width <= r.total; q += 2 * width) two_chunks(r, q);
      for (; q < r.total; q += width) chunk(r, q);
      end_row(r);
    }
    add_sums();
  }
  // List entries [q0, q1) of the plain form, `width` at a time.
  void run_by_entries(std::uint32_t q0, std::uint32_t q1) {
    for (std::uint32_t q = q0; q < q1; q += width) entries(q, q1);
    add_sums();
  }
  void add_sums() {
    if constexpr (M::energy) {
      k_.energy += sum(en_);
      k_.virial += sum(vir_);
    }
  }
  MODMD_PAIR_INLINE void decode(std::size_t r) {
    detail::decode_row(k_.code, k_.offset, k_.image, r, k_.rowbuf + (r & 1) * k_.rowcap, split_of_[r & 1], total_of_[r & 1]);
  }
  // Particle i's values broadcast to every lane, its sums zeroed, and where its partners are.
  MODMD_PAIR_INLINE void begin_row(Row& r, std::size_t i) {
    r.i = i;
    for (int a = 0; a < D; ++a) r.xi[a] = real(k_.x[D * i + a]);
    if constexpr ((in & velocity) != 0)
      for (int a = 0; a < D; ++a) r.vi[a] = real(k_.v[D * i + a]);
    if constexpr ((in & radius) != 0) r.Ri = real(M::uniform ? k_.uniform_radius : k_.radius[i]);
    if constexpr ((in & mass) != 0) r.mi = real(k_.inv_mass[i]);
    if constexpr ((in & angular_velocity) != 0)
      for (int a = 0; a < W; ++a) r.wi[a] = real(k_.w[W * i + a]);
    r.fi.fill(real(0.0));
    r.xacc.fill(real(0.0));
    r.ui = real(0.0);
    if constexpr (M::compact) {
      r.partners = k_.rowbuf + (i & 1) * k_.rowcap;
      r.split = split_of_[i & 1];
      r.total = total_of_[i & 1];
      r.ord0 = k_.row_start ? k_.row_start[i] : 0;
    } else {
      r.partners = k_.j + k_.offset[i];
      r.split = k_.image[i] - k_.offset[i];
      r.total = k_.offset[i + 1] - k_.offset[i];
      r.ord0 = k_.offset[i];
    }
  }
  MODMD_PAIR_INLINE void end_row(const Row& r) {
    const std::size_t i = r.i;
    for (int a = 0; a < D; ++a) k_.f[D * i + a] += sum(r.fi[a]);
    if constexpr (M::per_particle) k_.channels[k_.stride * i + k_.c_energy] += sum(r.ui);
    if constexpr (M::extras)
      for (int c = 0; c < X; ++c) k_.channels[k_.stride * i + k_.c_extra + static_cast<std::size_t>(c)] += sum(r.xacc[c]);
  }

  // Partners q ... q + width - 1 of row i (lanes past the row's end: i itself, masked).
  MODMD_PAIR_INLINE void chunk(Row& r, std::uint32_t q) {
    const std::size_t i = r.i;
    const unsigned n = std::min<std::uint32_t>(width, r.total - q);
    const std::uint32_t* jl = r.partners + q;
    if (!M::compact && n < unsigned(width)) {  // (the compact buffer is padded already)
      detail::pad_lanes(jl, n, static_cast<std::uint32_t>(i), tail_);
      jl = tail_;
    }
    const mask valid = first(n);
    P p;
    fill(p, r, jl, q, valid);
    if constexpr (bonded_of<E>()) bonds(p, row_partners(r.i), jl, r.ord0 + q, n, valid);
    const mask m = interacting(p, valid);
    if (none(m)) return;
    e_(p);
    add(r, p, m, jl);
  }
  // Entries q ... q + width - 1 (lanes past q1: particle il[0] with itself, masked).
  MODMD_PAIR_INLINE void entries(std::uint32_t q, std::uint32_t q1) {
    const unsigned n = std::min<std::uint32_t>(width, q1 - q);
    const std::uint32_t *il = k_.row_of + q, *jl = k_.j + q;
    if (n < unsigned(width)) {
      detail::pad_lanes(jl, n, il[0], tail_);
      detail::pad_lanes(il, n, il[0], itail_);
      il = itail_;
      jl = tail_;
    }
    const mask valid = first(n);
    P p;
    fill_entries(p, il, jl, valid);
    if constexpr (bonded_of<E>()) bonds(p, [il] { return partners_of(il); }, jl, q, n, valid);
    const mask m = interacting(p, valid);
    if (none(m)) return;
    e_(p);
    add_entries(p, m, il, jl);
  }
  // Two full chunks, q and q + width, in one step: the evaluator's work of one overlaps the
  // other's (two independent chains of dependent operations, where one chunk's chain alone
  // leaves the processor waiting), and their sums follow in order.
  MODMD_PAIR_INLINE void two_chunks(Row& r, std::uint32_t q) {
    const std::uint32_t *ja = r.partners + q, *jb = ja + width;
    const mask valid = first(width);
    P a, b;
    fill(a, r, ja, q, valid);
    fill(b, r, jb, q + width, valid);
    if constexpr (bonded_of<E>()) {
      bonds(a, row_partners(r.i), ja, r.ord0 + q, width, valid);
      bonds(b, row_partners(r.i), jb, r.ord0 + q + width, width, valid);
    }
    const mask ma = interacting(a, valid), mb = interacting(b, valid);
    const bool in_a = any(ma), in_b = any(mb);
    if (in_a && in_b) {
      e_(a);
      e_(b);
      add(r, a, ma, ja);
      add(r, b, mb, jb);
    } else if (in_a) {
      e_(a);
      add(r, a, ma, ja);
    } else if (in_b) {
      e_(b);
      add(r, b, mb, jb);
    }
  }
  MODMD_PAIR_INLINE mask interacting(const P& p, const mask& valid) const {
    if constexpr (requires { e_.interacts(p); }) return valid & e_.interacts(p);
    else return valid & (p.r2 < rc2_);
  }
  // A chunk of row r: the displacement (minimum image where the chunk reaches across a periodic
  // face) and what the evaluator reads, with i's values broadcast.
  MODMD_PAIR_INLINE void fill(P& p, const Row& r, const std::uint32_t* jl, std::uint32_t q, const mask& valid) const {
    displacement(p, r.xi, jl, q + width > r.split, valid);  // (for a plain partner the image shift is zero)
    if constexpr ((in & velocity) != 0) velocity_difference(p, r.vi, jl);
    if constexpr ((in & radius) != 0) p.radius_i = r.Ri;
    if constexpr ((in & mass) != 0) p.inv_mass_i = r.mi;
    if constexpr ((in & angular_velocity) != 0) p.w_i = r.wi;
    partner_data(p, jl, [&](int) { return k_.species[r.i]; });
  }
  // A chunk of entries: i's values loaded per lane like the partners'; the minimum image on
  // every lane (the shift is zero where it is not needed).
  MODMD_PAIR_INLINE void fill_entries(P& p, const std::uint32_t* il, const std::uint32_t* jl, const mask& valid) const {
    std::array<real, D> xi;
    load_vectors<D>(k_.x, il, xi);
    displacement(p, xi, jl, true, valid);
    if constexpr ((in & velocity) != 0) {
      std::array<real, D> vi;
      load_vectors<D>(k_.v, il, vi);
      velocity_difference(p, vi, jl);
    }
    if constexpr ((in & radius) != 0) p.radius_i = M::uniform ? real(k_.uniform_radius) : gather(k_.radius, il);
    if constexpr ((in & mass) != 0) p.inv_mass_i = gather(k_.inv_mass, il);
    if constexpr ((in & angular_velocity) != 0) rotation_of(p.w_i, il);
    partner_data(p, jl, [&](int l) { return k_.species[il[l]]; });
  }
  MODMD_PAIR_INLINE void displacement(P& p, const std::array<real, D>& xi, const std::uint32_t* jl, bool image,
                                      const mask& valid) const {
    std::array<real, D> xj;
    load_vectors<D>(k_.x, jl, xj);
    for (int a = 0; a < D; ++a) p.d[a] = xi[a] - xj[a];
    if (image)
      for (int a = 0; a < D; ++a)
        p.d[a] = p.d[a] - Lp_[a] * (xsimd::trunc(p.d[a] * invL_[a] + real(8.5)) - real(8.0));
    real r2 = p.d[0] * p.d[0];
    for (int a = 1; a < D; ++a) r2 = r2 + p.d[a] * p.d[a];
    p.r2 = select(valid, r2, safe2_);
  }
  // The angular velocities of the particles in the lanes (W components each).
  MODMD_PAIR_INLINE void rotation_of(std::array<real, W>& w, const std::uint32_t* l) const {
    if constexpr (W == D) load_vectors<D>(k_.w, l, w);
    else w[0] = gather(k_.w, l);
  }
  MODMD_PAIR_INLINE void velocity_difference(P& p, const std::array<real, D>& vi, const std::uint32_t* jl) const {
    std::array<real, D> vj;
    load_vectors<D>(k_.v, jl, vj);
    for (int a = 0; a < D; ++a) p.dv[a] = vi[a] - vj[a];
  }
  // The partners' radii and masses, and the species pair's coefficients (species_i(lane): i's species).
  template <class SpeciesI>
  MODMD_PAIR_INLINE void partner_data(P& p, const std::uint32_t* jl, SpeciesI species_i) const {
    if constexpr ((in & radius) != 0) p.radius_j = M::uniform ? p.radius_i : gather(k_.radius, jl);
    if constexpr ((in & mass) != 0) p.inv_mass_j = gather(k_.inv_mass, jl);
    if constexpr ((in & angular_velocity) != 0) rotation_of(p.w_j, jl);
    if constexpr (K > 0) {
      alignas(64) std::uint32_t idx[width];
      for (int l = 0; l < width; ++l)
        idx[l] = (species_i(l) * k_.species_count + k_.species[jl[l]]) * static_cast<std::uint32_t>(K);
      for (int c = 0; c < K; ++c) p.c[c] = gather(k_.table + c, idx);
    }
  }
  // The chunk's bonds (pair ordinals ord ...); at an accepted state the evaluator's bond() gives
  // the new ones, and the lanes that changed are recorded for the events (is(): the lanes' i).
  template <class Is>
  MODMD_PAIR_INLINE void bonds(P& p, Is is, const std::uint32_t* jl, std::uint32_t ord, unsigned n, const mask& valid) {
    const mask old = from_bits(bits_of_bytes(k_.on + ord)) & valid;
    p.bonded = old;
    for (int h = 0; h < H; ++h) p.history[h] = real::load_unaligned(k_.history[h] + ord);
    if constexpr (M::fused) {
      const mask now = e_.bond(p) & valid;
      const unsigned formed = bits(now);
      if (const unsigned changed = formed ^ bits(old))  // (xsimd 8.1's ^ of AVX-512 masks is an or)
        record_changes(k_, is(), partners_of(jl), ord, n, changed, formed);
      p.bonded = now;
      for (int h = 0; h < H; ++h) detail::store_first(k_.history[h] + ord, select(now, p.history[h], real(0.0)), n);
    }
  }
  // The interacting lanes' forces (on i into the row's sum, on the partners at once: Newton's
  // third law), energy, virial and per-particle channels.
  MODMD_PAIR_INLINE void add(Row& r, const P& p, const mask& m, const std::uint32_t* jl) {
    const unsigned set = bits(m);
    const std::array<real, D> g = pair_force(p, m);
    for (int a = 0; a < D; ++a) r.fi[a] = r.fi[a] + g[a];
    add_partners(p, m, g, jl, set);
    if constexpr (M::per_particle) r.ui = r.ui + half_energy(p, m);
    if constexpr (M::extras)
      for (int c = 0; c < X; ++c) r.xacc[c] = r.xacc[c] + select(m, p.extra_i[c], real(0.0));
  }
  // The same for a chunk of entries, i's shares into its own memory lane by lane.
  MODMD_PAIR_INLINE void add_entries(const P& p, const mask& m, const std::uint32_t* il, const std::uint32_t* jl) {
    const unsigned set = bits(m);
    const std::array<real, D> g = pair_force(p, m);
    add_vectors<D, false>(k_.f, il, set, g);
    add_partners(p, m, g, jl, set);
    if constexpr (M::per_particle) add_scalars(k_.channels, k_.stride, k_.c_energy, il, set, half_energy(p, m));
    if constexpr (M::extras)
      for (int c = 0; c < X; ++c)
        add_scalars(k_.channels, k_.stride, k_.c_extra + static_cast<std::size_t>(c), il, set, p.extra_i[c]);
  }
  // The force on i of the interacting lanes (zero in the others).
  MODMD_PAIR_INLINE std::array<real, D> pair_force(const P& p, const mask& m) const {
    const real fr = select(m, p.force, real(0.0));
    std::array<real, D> g;
    for (int a = 0; a < D; ++a) g[a] = fr * p.d[a];
    if constexpr (noncentral_of<E>())
      for (int a = 0; a < D; ++a) g[a] = g[a] + select(m, p.fv[a], real(0.0));
    return g;
  }
  MODMD_PAIR_INLINE real half_energy(const P& p, const mask& m) const { return select(m, real(0.5) * p.energy, real(0.0)); }
  // The partners' shares (force, per-particle channels) and the sums of energy and virial.
  MODMD_PAIR_INLINE void add_partners(const P& p, const mask& m, const std::array<real, D>& g, const std::uint32_t* jl,
                                      unsigned set) {
    add_vectors<D, true>(k_.f, jl, set, g);
    if constexpr (M::energy) {
      en_ = en_ + select(m, p.energy, real(0.0));
      if constexpr (noncentral_of<E>()) {
        real w = g[0] * p.d[0];
        for (int a = 1; a < D; ++a) w = w + g[a] * p.d[a];
        vir_ = vir_ + w;
      } else {
        vir_ = vir_ + select(m, p.force, real(0.0)) * p.r2;
      }
    }
    if constexpr (M::per_particle) add_scalars(k_.channels, k_.stride, k_.c_energy, jl, set, half_energy(p, m));
    if constexpr (M::extras)
      for (int c = 0; c < X; ++c)
        add_scalars(k_.channels, k_.stride, k_.c_extra + static_cast<std::size_t>(c), jl, set, p.extra_j[c]);
  }

  // Bonds that formed or broke in a chunk (rare): flags and events, out of the loop's code.
  // (The partners by value: a pointer into the row's padded chunk would let the row escape.)
  using Partners = std::array<std::uint32_t, width>;
  static MODMD_PAIR_INLINE Partners partners_of(const std::uint32_t* jl) {
    Partners js;
    std::copy_n(jl, width, js.begin());
    return js;
  }
  // Row i's particle in every lane, made only where a bond changed.
  static MODMD_PAIR_INLINE auto row_partners(std::size_t i) {
    return [i] {
      Partners is;
      is.fill(static_cast<std::uint32_t>(i));
      return is;
    };
  }
  [[gnu::noinline, gnu::cold]] static void record_changes(Loop<D, E>& k, Partners il, Partners jl, std::uint32_t ord,
                                                          unsigned n, unsigned changed, unsigned formed) {
    for (unsigned l = 0; l < n; ++l)
      if ((changed >> l) & 1u) {
        k.on[ord + l] = static_cast<std::uint8_t>((formed >> l) & 1u);
        k.changes->push_back({il[l], jl[l], ord + l, ((formed >> l) & 1u) != 0});
      }
  }

  Loop<D, E>& k_;
  const E& e_;
  const real rc2_, safe2_;
  std::array<real, D> Lp_, invL_;
  real en_ = real(0.0), vir_ = real(0.0);
  std::uint32_t split_of_[2] = {0, 0}, total_of_[2] = {0, 0};  // compact form: the two decoded rows
  alignas(64) std::uint32_t tail_[width], itail_[width];         // plain form: the last chunk, padded
};
#undef MODMD_PAIR_INLINE

// Rows [lo, hi) into the loop's targets. Flattened: everything the loop calls, the evaluator
// included, is inlined into it (a call would send the pair's lanes through memory), except
// record_changes.
template <int D, class E, class M>
[[gnu::flatten]] void rows(Loop<D, E>& k, std::size_t lo, std::size_t hi) {
  RowLoop<D, E, M>(k).run(lo, hi);
}

}  // namespace modmd::pair
