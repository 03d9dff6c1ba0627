// Hysteretic capillary bridges between wet grains (digest section 4, thesis eq. 3.6). For two
// particles of radii R_a, R_b at distance r, xi = r / (R_a + R_b); the radial force (positive =
// repulsive) of a bridged pair is
//   F(xi) = f0 [xi^-13 - (xi - 1) / ((xi0 - 1) xi0^13) - 1]
// up to rupture at xi > rupture ("harmonic": linear attraction); "constant" uses it up to xi0 and
// F = -f0 from there to rupture. Hysteresis: a bridge forms when the pair touches (xi <= 1) and
// ruptures beyond the rupture distance; an unbridged pair feels nothing. While bridged the force
// is conservative with U_b(xi) = -(R_a + R_b) int_1^xi F dxi' (U_b = 0 at contact):
//   U_b = S f0 [(xi^-12 - 1)/12 + (xi - 1)^2 / (2 c) + (xi - 1)],  c = (xi0 - 1) xi0^13,
// (constant model beyond xi0: U_b(xi0) + S f0 (xi - xi0)). A rupture, detected at the first
// accepted step beyond R_c, dissipates the stored energy (see urupture()); a bridge formed at an overlap xi < 1 starts with U_b(xi) > 0, booked as a
// negative dissipation. So kinetic + bridge + dissipated energy is conserved up to integration
// error. Bridges change only in accept() (once per accepted step).
#include <cmath>
#include <cstring>
#include <modmd/parallel.hpp>
#include <modmd/plugin.hpp>

#include <modmd/simd.hpp>
#if MODMD_AVX512
#define MODMD_CB_AVX512 1
#else
#define MODMD_CB_AVX512 0
#endif

#include "../common/pair_bonds.hpp"

namespace {
using namespace modmd;

enum class Model { Harmonic, Constant };

struct Law {
  double f0, xi0, rupture, c, inv_c;
  // force / f0 (with 1/xi given) and potential / (S f0) as functions of xi, for both models
  template <Model M>
  double force_inv(double xi, double xinv) const {
    if (M == Model::Constant && xi > xi0) return -f0;
    const double x2 = xinv * xinv, x4 = x2 * x2, x12 = x4 * x4 * x4;
    return f0 * (x12 * xinv - (xi - 1.0) * inv_c - 1.0);
  }
  double shape(double x) const {  // U_b / (S f0) of eq. 3.6
    const double x2 = 1.0 / (x * x), x4 = x2 * x2, x12 = x4 * x4 * x4;
    return (x12 - 1.0) / 12.0 + (x - 1.0) * (x - 1.0) / (2.0 * c) + (x - 1.0);
  }
  template <Model M>
  double potential(double xi, double S) const {  // U_b, zero at contact
    if (M == Model::Constant && xi > xi0) return S * f0 * shape(xi0) + S * f0 * (xi - xi0);
    return S * f0 * shape(xi);
  }
};

template <int D>
class CapillaryBridge final : public Force<D> {
 public:
  explicit CapillaryBridge(const Params& p)
      : model_(p.string("model") == "constant" ? Model::Constant : Model::Harmonic),
        radius_(p.has("radius") ? p.number("radius") : 0.0) {
    law_.f0 = p.number("f0");
    law_.xi0 = p.has("xi0") ? p.number("xi0") : (model_ == Model::Constant ? 1.05 : 1.02);
    law_.rupture = p.number("rupture");
    if (!(law_.xi0 > 1.0)) throw ParamError("xi0", "must be > 1 (the force is -f0 at xi0, beyond contact)");
    if (!(law_.rupture > 1.0)) throw ParamError("rupture", "must be > 1 (bridges rupture beyond contact)");
    if (model_ == Model::Constant && law_.xi0 > law_.rupture)
      throw ParamError("xi0", "the constant model needs xi0 <= rupture");
    law_.c = (law_.xi0 - 1.0) * std::pow(law_.xi0, 13);
    law_.inv_c = 1.0 / law_.c;
  }

  Requirements requirements() const override {
    Requirements r;
    if (radius_ <= 0) r.fields.push_back(fields::radius);
    r.provides = {"bridges", "bridge_energy", "dissipated_energy"};
    return r;
  }
  void setup(const SetupContext<D>& ctx) override {
    double rmax = radius_;
    if (radius_ <= 0)
      for (double r : ctx.particles.field(fields::radius)) {
        if (!(r > 0)) throw std::runtime_error("every radius must be > 0");
        rmax = std::max(rmax, r);
      }
    cutoff_ = law_.rupture * 2.0 * rmax;
    dt_ = ctx.dt;
    inv_S_ = radius_ > 0 ? 0.5 / radius_ : 0.0;
  }
  double cutoff() const override { return cutoff_; }
  bool has_history() const override { return true; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    run<false>(ctx, req, out);
  }
  // Forms and ruptures bridges at the accepted positions, books the energies, and computes the
  // forces there, in one pass.
  void accept_and_compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    run<true>(ctx, req, out);
  }
  void accept(const ForceContext<D>& ctx) override {  // alone (not used by the pipeline)
    auto keep = ctx.particles.f;
    ForceResult r;
    run<true>(ctx, ForceRequest{}, r);
    ctx.particles.f = std::move(keep);
  }

  void bonds(const Particles<D>& P, std::vector<typename Force<D>::Bond>& out) const override {
    out.clear();
    if (!list_) return;
    const auto& on = bonds_.on();
    const PairList& L = *list_;
    if (on.size() != L.pairs()) return;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
        if (on[k]) out.push_back({static_cast<std::uint32_t>(i), L.j[k], law_.rupture * (R(P, i) + R(P, L.j[k]))});
  }

  void save_state(StateArchive& a) const override { bonds_.save(a); }
  void load_state(const StateArchive& a) override { bonds_.load(a); }

 private:
  template <bool Fused>
  void run(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    bonds_.sync(*ctx.pairs, ctx.particles);
    const bool ev = req.energy || req.virial || req.per_particle_energy;
    if (model_ == Model::Constant) {
      if (ev) return pairs<Model::Constant, true, Fused>(ctx, req, out);
      return pairs<Model::Constant, false, Fused>(ctx, req, out);
    }
    if (ev) return pairs<Model::Harmonic, true, Fused>(ctx, req, out);
    pairs<Model::Harmonic, false, Fused>(ctx, req, out);
  }
  double R(const Particles<D>& P, std::size_t i) const { return radius_ > 0 ? radius_ : P.field(fields::radius)[i]; }

  // One bridge event of the fused pass (a formation or a rupture). The kernels only collect
  // them; they go into the per-particle fields after the pass, in list order, so that no two
  // threads write the fields of the same partner j and the sums are those of one thread.
  struct Event {
    std::uint32_t i, j;
    double half;  // into dissipated_energy: +U/2 (rupture) or -U/2 (formation), to each particle
    double dc;    // into bridges: -1 or +1
  };
  // What the kernels read and write (one per thread: f, tally and events are the thread's own).
  struct Rows {
    const Vec<D>* x;
    const Vec<D>* v;
    const double* rad;  // radius field, or null (one radius)
    double Ru;          // for the AVX-512 kernel: the radius if all are equal, else 0 (per lane)
    std::size_t entries;  // list entries (bond flags)
    const std::uint32_t *off, *img, *nb;
    std::uint8_t* on;
    Vec<D>* f;
    bonds::EnergyTally* tally;
    std::vector<Event>* events;
  };

  // The pair loop. Fused = true is the accepted state (accept_and_compute): bridges form and
  // rupture in the same pass that computes the forces, so each list entry's distance is computed
  // once per step; false: a trial state, the bridges as they are. Threads as in lennard-jones
  // (parallel.hpp): fixed ranges of rows with equal entry counts, partner forces into per-thread
  // buffers, partial sums and events combined in thread order (bit-reproducible for a fixed
  // thread count). Steps that fill per-particle energy fields run in one thread, scalar.
  template <Model M, bool EV, bool Fused>
  void pairs(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    list_ = &L;
    const std::size_t n = P.size();
    double* pe = EV && req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    double* be = EV && req.energy ? P.field("bridge_energy").data() : nullptr;
    if (be) std::fill(be, be + n, 0.0);
    double* diss = Fused ? P.field("dissipated_energy").data() : nullptr;
    double* count = Fused ? P.field("bridges").data() : nullptr;
    if constexpr (Fused) begin_commit<M>(ctx);
    Rows k{};
    k.x = P.x.data();
    k.v = P.v.data();
    k.rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    k.off = L.offset.data();
    k.img = L.image.data();
    k.nb = L.j.data();
    k.on = bonds_.on().data();
    const bool per_particle = pe || be;
    const int T = per_particle || n < 2048 ? 1 : thread_count();
    split_.split(k.off, n, T, bounds_);  // (RowSplit: by pair counts, or also by speed, parallel.hpp)
    scratch_.prepare(n, T);
    part_.assign(2 * static_cast<std::size_t>(T), 0.0);
    if (events_.size() < static_cast<std::size_t>(T)) events_.resize(static_cast<std::size_t>(T));
    const bool simd = D == 3 && !per_particle && cpu_has_avx512();
    k.entries = L.pairs();
    k.Ru = radius_;
    if (simd && k.rad && n > 0) {  // equal radii in the field: no per-lane radii (O(N), cheap)
      const auto [rmin, rmax] = std::minmax_element(k.rad, k.rad + n);
      k.Ru = *rmin == *rmax ? *rmin : 0.0;
    }
    Vec<D>* f = P.f.data();
    const Box<D>& box = ctx.box;
#pragma omp parallel num_threads(T) if (T > 1)
    {
      const int t = T > 1 ? thread_index() : 0;
      Rows kt = k;
      kt.f = scratch_.target(t, f);
      bonds::EnergyTally tally;  // the fields only with one thread (per_particle)
      tally.pe = pe;
      tally.be = be;
      kt.tally = &tally;
      kt.events = &events_[static_cast<std::size_t>(t)];
      kt.events->clear();
      const std::size_t lo = bounds_[static_cast<std::size_t>(t)], hi = bounds_[static_cast<std::size_t>(t) + 1];
      split_.begin(t);
      if (simd) rows_avx512<M, EV, Fused>(kt, box, lo, hi);
      else rows<M, EV, Fused>(kt, box, lo, hi);
      split_.end(t);
      part_[2 * static_cast<std::size_t>(t)] = tally.energy;
      part_[2 * static_cast<std::size_t>(t) + 1] = tally.virial;
      if (T > 1) {
#pragma omp barrier
        std::size_t a, b;
        thread_range(n, t, T, a, b);
        scratch_.reduce_and_clear(f, a, b);
      }
    }
    if (T > 1) scratch_.cleared();  // every particle's range was reduced: the buffers are zero
    split_.update(k.off, bounds_);
    if constexpr (Fused)
      for (int t = 0; t < T; ++t)  // in thread order = list order
        for (const Event& e : events_[static_cast<std::size_t>(t)]) {
          diss[e.i] += e.half;
          diss[e.j] += e.half;
          count[e.i] += e.dc;
          count[e.j] += e.dc;
        }
    if constexpr (EV) {
      double energy = 0, virial = 0;
      for (int t = 0; t < T; ++t) {
        energy += part_[2 * static_cast<std::size_t>(t)];
        virial += part_[2 * static_cast<std::size_t>(t) + 1];
      }
      out.energy += energy;
      out.virial += virial;
    }
  }

  // Portable kernel: rows [lo, hi).
  template <Model M, bool EV, bool Fused>
  void rows(const Rows& k, const Box<D>& box, std::size_t lo, std::size_t hi) const {
    for (std::size_t i = lo; i < hi; ++i) {
      Vec<D> fi{};
      entries<M, EV, Fused>(k, box, i, k.off[i], k.off[i + 1], fi);
      for (int a = 0; a < D; ++a) k.f[i][a] += fi[a];
    }
  }
  // List entries [qa, qb) of row i, the force on i into fi (also the AVX-512 kernel's path for
  // the chunks with an event).
  template <Model M, bool EV, bool Fused>
  void entries(const Rows& k, const Box<D>& box, std::size_t i, std::uint32_t qa, std::uint32_t qb, Vec<D>& fi) const {
    const double rc2 = law_.rupture * law_.rupture;
    const Vec<D> xi_ = k.x[i];
    const double Ri = k.rad ? k.rad[i] : radius_;
    const std::uint32_t kimg = k.img[i];
    std::uint8_t* on = k.on;
    Vec<D>* f = k.f;
    for (std::uint32_t q = qa; q < qb; ++q) {
      if (!Fused && !on[q]) continue;
      const std::uint32_t j = k.nb[q];
      Vec<D> d;
      for (int a = 0; a < D; ++a) d[a] = xi_[a] - k.x[j][a];
      if (q >= kimg) box.minimum_image(d);
      const double r2 = dot<D>(d, d);
      const double S = Ri + (k.rad ? k.rad[j] : radius_);
      const double S2 = S * S;
      if constexpr (Fused) {
        if (on[q]) {
          if (r2 > rc2 * S2) {  // rupture: the stored energy is lost
            const double u = urupture<M>(k.v, i, j, d, std::sqrt(r2), S);
            k.events->push_back({static_cast<std::uint32_t>(i), j, 0.5 * u, -1.0});
            on[q] = 0;
            continue;
          }
        } else {
          if (r2 > S2) continue;
          on[q] = 1;  // contact: a bridge forms; an overlap's U_b > 0 appears from nothing
          const double u = law_.template potential<M>(std::sqrt(r2) / S, S);
          k.events->push_back({static_cast<std::uint32_t>(i), j, -(0.5 * u), 1.0});
        }
      } else {
        if (r2 > rc2 * S2) continue;  // ruptures at the next accepted step; no force beyond rupture
      }
      // F(xi) with xi = r / S: one square root and one division per pair (1/r), 1/S per pair
      // only for unequal radii.
      const double inv_r = 1.0 / std::sqrt(r2);
      const double r = r2 * inv_r;
      const double inv_S = k.rad ? 1.0 / S : inv_S_;
      const double xi = r * inv_S, xinv = S * inv_r;
      const double F = law_.template force_inv<M>(xi, xinv);
      const double sc = F * inv_r;
      for (int a = 0; a < D; ++a) {
        fi[a] += sc * d[a];
        f[j][a] -= sc * d[a];
      }
      if constexpr (EV) {
        const double u = law_.template potential<M>(xi, S);
        k.tally->add(i, j, u, F * r);
      }
    }
  }

#if MODMD_CB_AVX512
  // AVX-512 kernel (3D), the lennard-jones layout: 8 list entries of a row at a time, the
  // partners' positions by 256-bit loads and a transpose, their radii by a gather (unless all
  // radii are equal), the forces on them back lane by lane. The bond flags of the 8 entries
  // give a lane mask. In the common chunk nothing forms or ruptures: the force of the bonded
  // lanes in SIMD. A chunk with an event (some lane forms or ruptures a bridge; 0.14 % of the
  // chunks in bench/granular) goes through the scalar entries() instead.
  // Distances, minimum image, S and the thresholds are computed with the scalar code's
  // operations in its order (no contraction into FMA: -ffp-contract=off for this file), so the
  // decisions are the scalar ones bit for bit, and so is every pair's force; only the summation
  // order of the force on i and of the energy differs.
  // Box::minimum_image on the lanes in mi: d -= L (trunc(d / L + 8.5) - 8)
  __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) static inline __m512d image(
      __m512d d, __m512d L, __m512d iL, __m512d c85, __m512d c8, __mmask8 mi) {
    constexpr int trunc = _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC;
    const __m512d w = _mm512_sub_pd(_mm512_roundscale_pd(_mm512_add_pd(_mm512_mul_pd(d, iL), c85), trunc), c8);
    return _mm512_mask_sub_pd(d, mi, d, _mm512_mul_pd(L, w));
  }

  template <Model M, bool EV, bool Fused>
  __attribute__((target("avx512f,avx512dq,avx512vl"))) void rows_avx512(const Rows& k, const Box<D>& box,
                                                                         std::size_t lo, std::size_t hi) const {
    if constexpr (D != 3) {
      rows<M, EV, Fused>(k, box, lo, hi);
    } else {
      const double* X = &k.x->front();
      double* F = &k.f->front();
      const double* rad = k.rad;
      const __m512d one = _mm512_set1_pd(1.0), zero = _mm512_setzero_pd();
      const __m512d rc2 = _mm512_set1_pd(law_.rupture * law_.rupture), f0 = _mm512_set1_pd(law_.f0),
                    mf0 = _mm512_set1_pd(-law_.f0), invc = _mm512_set1_pd(law_.inv_c), xi0 = _mm512_set1_pd(law_.xi0),
                    c12 = _mm512_set1_pd(12.0), twoc = _mm512_set1_pd(2.0 * law_.c),
                    g0 = _mm512_set1_pd(law_.shape(law_.xi0));
      // one radius (the key, or the field's radii all equal): S and 1/S as the scalar code has them
      const bool lanes = k.Ru <= 0;
      const __m512d iS0 = _mm512_set1_pd(rad ? 1.0 / (k.Ru + k.Ru) : inv_S_), S0 = _mm512_set1_pd(k.Ru + k.Ru);
      const __m512d c85 = _mm512_set1_pd(8.5), c8 = _mm512_set1_pd(8.0);
      double Lp[3], iL[3];
      for (int a = 0; a < 3; ++a) {
        Lp[a] = box.periodic(a) ? box.length(a) : 0.0;
        iL[a] = box.periodic(a) && box.length(a) > 0 ? 1.0 / box.length(a) : 0.0;
      }
      const __m512d Lx = _mm512_set1_pd(Lp[0]), Ly = _mm512_set1_pd(Lp[1]), Lz = _mm512_set1_pd(Lp[2]);
      const __m512d ix = _mm512_set1_pd(iL[0]), iy = _mm512_set1_pd(iL[1]), iz = _mm512_set1_pd(iL[2]);
      __m512d en = zero, vir = zero;
      for (std::size_t i = lo; i < hi; ++i) {
        const __m512d xi = _mm512_set1_pd(X[3 * i]), yi = _mm512_set1_pd(X[3 * i + 1]),
                      zi = _mm512_set1_pd(X[3 * i + 2]);
        const double Ri = rad ? rad[i] : radius_;
        const __m512d vRi = _mm512_set1_pd(Ri);
        __m512d fx = zero, fy = zero, fz = zero;
        Vec<D> fs{};  // from the chunks done by the scalar code
        const std::uint32_t q0 = k.off[i], qi = k.img[i], q1 = k.off[i + 1];
        for (std::uint32_t q = q0; q < q1; q += 8) {
          const std::uint32_t rem = q1 - q, cnt = rem >= 8 ? 8u : rem;
          const __mmask8 m = rem >= 8 ? __mmask8(0xFF) : static_cast<__mmask8>((1u << rem) - 1u);
          std::uint64_t fl = 0;
          if (q + 8 <= k.entries) std::memcpy(&fl, k.on + q, 8);  // lanes beyond the row: masked
          else std::memcpy(&fl, k.on + q, cnt);
          const __mmask8 b = static_cast<__mmask8>(
              _mm512_test_epi64_mask(_mm512_cvtepu8_epi64(_mm_cvtsi64_si128(static_cast<long long>(fl))),
                                     _mm512_set1_epi64(0xFF)) &
              m);
          if (!Fused && !b) continue;  // a trial state: only bridged pairs count
          const std::uint32_t* jq = k.nb + q;
          std::uint32_t jl[8];
          avx512::partner_offsets(jq, cnt, jl);
          __m512d dx, dy, dz;
          avx512::load_xyz(X, jl, dx, dy, dz);
          dx = _mm512_sub_pd(xi, dx);
          dy = _mm512_sub_pd(yi, dy);
          dz = _mm512_sub_pd(zi, dz);
          if (q + 8 > qi) {  // entries from qi on are across a periodic face
            const __mmask8 mi = qi > q ? static_cast<__mmask8>(m & ~((1u << (qi - q)) - 1u)) : m;
            dx = image(dx, Lx, ix, c85, c8, mi);
            dy = image(dy, Ly, iy, c85, c8, mi);
            dz = image(dz, Lz, iz, c85, c8, mi);
          }
          const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
                                           _mm512_mul_pd(dz, dz));
          __m512d S;
          if (lanes) {
            const __m256i idx = _mm256_maskz_loadu_epi32(m, jq);
            S = _mm512_add_pd(vRi, _mm512_mask_i32gather_pd(zero, m, idx, rad, 8));
          } else {
            S = S0;
          }
          const __m512d S2 = _mm512_mul_pd(S, S);
          const __m512d lim = _mm512_mul_pd(rc2, S2);
          __mmask8 c;
          if constexpr (Fused) {
            const __mmask8 rupture = _mm512_mask_cmp_pd_mask(b, r2, lim, _CMP_GT_OQ);
            const __mmask8 form = _mm512_mask_cmp_pd_mask(static_cast<__mmask8>(m & ~b), r2, S2, _CMP_NGT_UQ);
            if (rupture | form) {  // rare: the scalar code, which also books the events
              entries<M, EV, true>(k, box, i, q, q + cnt, fs);
              continue;
            }
            c = b;
          } else {
            c = _mm512_mask_cmp_pd_mask(b, r2, lim, _CMP_NGT_UQ);
          }
          if (!c) continue;
          const __m512d r2c = _mm512_mask_blend_pd(c, one, r2);
          const __m512d inv_r = _mm512_div_pd(one, _mm512_sqrt_pd(r2c));
          const __m512d r = _mm512_mul_pd(r2c, inv_r);
          const __m512d inv_S = lanes ? _mm512_div_pd(one, S) : iS0;
          const __m512d xv = _mm512_mul_pd(r, inv_S), xinv = _mm512_mul_pd(S, inv_r);
          const __m512d x2 = _mm512_mul_pd(xinv, xinv), x4 = _mm512_mul_pd(x2, x2);
          const __m512d x12 = _mm512_mul_pd(_mm512_mul_pd(x4, x4), x4);
          const __m512d xm1 = _mm512_sub_pd(xv, one);
          const __m512d core = _mm512_sub_pd(_mm512_mul_pd(x12, xinv), _mm512_mul_pd(xm1, invc));
          __m512d Fv = _mm512_mul_pd(f0, _mm512_sub_pd(core, one));
          __mmask8 beyond = 0;
          if constexpr (M == Model::Constant) {
            beyond = _mm512_mask_cmp_pd_mask(c, xv, xi0, _CMP_GT_OQ);
            Fv = _mm512_mask_mov_pd(Fv, beyond, mf0);
          }
          const __m512d sc = _mm512_maskz_mul_pd(c, Fv, inv_r);
          const __m512d gx = _mm512_mul_pd(sc, dx), gy = _mm512_mul_pd(sc, dy), gz = _mm512_mul_pd(sc, dz);
          fx = _mm512_add_pd(fx, gx);
          fy = _mm512_add_pd(fy, gy);
          fz = _mm512_add_pd(fz, gz);
          {  // Newton's third law, lane by lane (measured faster here than the reverse transpose
             // and masked 256-bit updates: few lanes per chunk are bridged)
            alignas(64) double bx[8], by[8], bz[8];
            _mm512_store_pd(bx, gx);
            _mm512_store_pd(by, gy);
            _mm512_store_pd(bz, gz);
            for (unsigned cc = c; cc; cc &= cc - 1) {
              const int l = __builtin_ctz(cc);
              double* Fj = F + jl[l];
              Fj[0] -= bx[l];
              Fj[1] -= by[l];
              Fj[2] -= bz[l];
            }
          }
          if constexpr (EV) {  // Law::potential, lane by lane the same operations
            const __m512d y2 = _mm512_div_pd(one, _mm512_mul_pd(xv, xv)), y4 = _mm512_mul_pd(y2, y2);
            const __m512d y12 = _mm512_mul_pd(_mm512_mul_pd(y4, y4), y4);
            const __m512d quad = _mm512_div_pd(_mm512_mul_pd(xm1, xm1), twoc);
            const __m512d shape = _mm512_add_pd(_mm512_add_pd(_mm512_div_pd(_mm512_sub_pd(y12, one), c12), quad), xm1);
            const __m512d Sf0 = _mm512_mul_pd(S, f0);
            __m512d u = _mm512_mul_pd(Sf0, shape);
            if constexpr (M == Model::Constant)
              u = _mm512_mask_add_pd(u, beyond, _mm512_mul_pd(Sf0, g0), _mm512_mul_pd(Sf0, _mm512_sub_pd(xv, xi0)));
            en = _mm512_add_pd(en, _mm512_maskz_mov_pd(c, u));
            vir = _mm512_add_pd(vir, _mm512_maskz_mul_pd(c, Fv, r));
          }
        }
        F[3 * i] += _mm512_reduce_add_pd(fx) + fs[0];
        F[3 * i + 1] += _mm512_reduce_add_pd(fy) + fs[1];
        F[3 * i + 2] += _mm512_reduce_add_pd(fz) + fs[2];
      }
      if constexpr (EV) {
        k.tally->energy += _mm512_reduce_add_pd(en);
        k.tally->virial += _mm512_reduce_add_pd(vir);
      }
    }
  }
#else
  template <Model M, bool EV, bool Fused>
  void rows_avx512(const Rows& k, const Box<D>& box, std::size_t lo, std::size_t hi) const {
    rows<M, EV, Fused>(k, box, lo, hi);
  }
#endif

  // The energy a rupture takes away: the stored U_b at the middle of the step in which the pair
  // crossed R_c (from its separation speed), the formula continued past R_c. The integrator
  // applied the bridge force at the start of that step and none at its end, so this is the
  // energy actually removed from K + U_b, to O(dt^2); U_b(R_c) itself differs by O(dt).
  template <Model M>
  double urupture(const Vec<D>* v, std::size_t i, std::size_t j, const Vec<D>& d, double r, double S) const {
    double rdot = 0;
    for (int a = 0; a < D; ++a) rdot += (v[i][a] - v[j][a]) * d[a];
    rdot /= r;
    return law_.template potential<M>((r - 0.5 * rdot * dt_) / S, S);
  }
  // Before the fused pass: bonds that fell out of a rebuilt list (farther than the list radius:
  // ruptured now), and the per-particle counts after a rebuild (they change incrementally).
  template <Model M>
  void begin_commit(const ForceContext<D>& ctx) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const auto& on = bonds_.on();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    double* diss = P.field("dissipated_energy").data();
    double* count = P.field("bridges").data();
    if (!bonds_.lost().empty()) {
      for (const auto& l : bonds_.lost()) {
        const std::uint32_t i = l.i, j = l.j;
        const double S = (rad ? rad[i] : radius_) + (rad ? rad[j] : radius_);
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = P.x[i][a] - P.x[j][a];
        ctx.box.minimum_image(d);
        const double u = urupture<M>(P.v.data(), i, j, d, std::sqrt(dot<D>(d, d)), S);
        diss[i] += 0.5 * u;
        diss[j] += 0.5 * u;
      }
      bonds_.lost().clear();
    }
    if (counted_builds_ != L.builds || counted_generation_ != P.generation()) {
      std::fill(count, count + P.size(), 0.0);
      for (std::size_t i = 0; i < P.size(); ++i)
        for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
          if (on[k]) {
            count[i] += 1.0;
            count[L.j[k]] += 1.0;
          }
      counted_builds_ = L.builds;
      counted_generation_ = P.generation();
    }
  }

  Model model_;
  double radius_;
  Law law_{};
  double cutoff_ = 0, dt_ = 0, inv_S_ = 0;
  std::uint64_t counted_builds_ = ~0ull, counted_generation_ = ~0ull;
  bonds::PairBonds<D> bonds_;
  const PairList* list_ = nullptr;
  std::vector<std::size_t> bounds_;
  RowSplit split_;
  ForceScratch<D> scratch_;
  std::vector<double> part_;
  std::vector<std::vector<Event>> events_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "capillary-bridge", modmd::Kind::Force, "1.0",
    "hysteretic capillary bridges between wet grains (thesis eq. 3.6): form on contact, rupture beyond R_c",
    {modmd::param_string("model", "harmonic",
                         "harmonic: eq. 3.6 up to rupture (linear attraction); constant: eq. 3.6 up to xi0, then "
                         "-f0 up to rupture",
                         {"harmonic", "constant"}),
     modmd::positive(modmd::param_float("f0", 1.0, "force", "bridge force scale F0 (the force at xi0 is -f0)")),
     modmd::optional_param(modmd::param_float("xi0", std::nullopt, "",
                                              "xi = r / (R_a + R_b) where F = -f0; default 1.02 (harmonic), 1.05 "
                                              "(constant)")),
     modmd::param_float("rupture", 1.1, "", "rupture distance R_c as a multiple of R_a + R_b"),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))},
    modmd::factory2<CapillaryBridge>(), modmd::factory3<CapillaryBridge>()})
