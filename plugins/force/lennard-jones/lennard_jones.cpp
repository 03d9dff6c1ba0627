// Lennard-Jones pair force (digest section 6): U(r) = 4 eps [(sigma/r)^12 - (sigma/r)^6] for
// r < r_c in three variants: truncated (the thesis), shifted by U(r_c) so that the energy is
// continuous at the cutoff, and force-shifted, U_fs(r) = U(r) - U(r_c) - (r - r_c) U'(r_c), whose
// force also goes to zero at r_c (Allen & Tildesley, 2nd ed., sec. 2.8, 5.2.3; Toxvaerd & Dyre,
// J. Chem. Phys. 134, 081102 (2011)). The standard tail corrections for energy and pressure of the
// truncated potential are optional (not for force-shifted, whose difference from the full
// potential is not confined to r > r_c).
#include <algorithm>
#include <cmath>
#include <modmd/parallel.hpp>
#include <modmd/plugin.hpp>

#include <modmd/simd.hpp>
#if MODMD_AVX512
#define MODMD_LJ_AVX512 1
#else
#define MODMD_LJ_AVX512 0
#endif

namespace {
using namespace modmd;

template <int D>
class LennardJones final : public Force<D> {
 public:
  explicit LennardJones(const Params& p)
      : eps_(p.number("epsilon")),
        sigma_(p.number("sigma")),
        rc_(p.number("cutoff")),
        shift_(p.boolean("shift")),
        tail_(p.boolean("tail_correction")) {
    if (p.has("variant")) {
      const std::string v = p.string("variant");
      if (shift_ && v == "truncated")
        throw ParamError("variant", "'truncated' contradicts shift = true; drop one of the two keys");
      shift_ = v != "truncated";
      fshift_ = v == "force-shifted";
    }
    if (fshift_ && tail_)
      throw ParamError("tail_correction",
                       "tail corrections apply to the truncated and shifted variants, not to force-shifted "
                       "(its difference from the full potential is not confined to r > r_c)");
    rc2_ = rc_ * rc_;
    sig2_ = sigma_ * sigma_;
    const double sr6 = std::pow(sigma_ / rc_, 6);
    ushift_ = shift_ ? 4.0 * eps_ * sr6 * (sr6 - 1.0) : 0.0;
    fc_ = fshift_ ? 24.0 * eps_ * sr6 * (2.0 * sr6 - 1.0) / rc_ : 0.0;  // |F(r_c)|
  }
  double cutoff() const override { return rc_; }
  bool reads_compact_pairs() const override { return true; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    // Dispatch once per evaluation on what is asked (and on the variant); the pair loop itself
    // has no such branches.
    if (fshift_) return dispatch<true>(ctx, req, out);
    dispatch<false>(ctx, req, out);
  }

  // Tail corrections per particle (energy) and pressure for a homogeneous fluid of density rho,
  // from e = (rho/2) int_rc^inf U(r) S_D(r) dr and p = -(rho^2 / 2D) int_rc^inf r U'(r) S_D(r) dr.
  double tail_energy_per_particle(double rho) const {
    const double s = sigma_ / rc_;
    if (D == 3) return (8.0 / 3.0) * M_PI * rho * eps_ * std::pow(sigma_, 3) * (std::pow(s, 9) / 3.0 - std::pow(s, 3));
    return M_PI * rho * eps_ * sig2_ * (0.4 * std::pow(s, 10) - std::pow(s, 4));
  }
  double tail_pressure(double rho) const {
    const double s = sigma_ / rc_;
    if (D == 3)
      return (16.0 / 3.0) * M_PI * rho * rho * eps_ * std::pow(sigma_, 3) * (2.0 / 3.0 * std::pow(s, 9) - std::pow(s, 3));
    return M_PI * rho * rho * eps_ * sig2_ * (2.4 * std::pow(s, 10) - 3.0 * std::pow(s, 4));
  }

 private:
  template <bool FS>
  void dispatch(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    if (ctx.pairs->compact) return dispatch2<FS, true>(ctx, req, out);
    dispatch2<FS, false>(ctx, req, out);
  }
  template <bool FS, bool C>
  void dispatch2(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    if (req.per_particle_energy) return pairs<true, true, FS, C>(ctx, out);
    if (req.energy || req.virial) return pairs<true, false, FS, C>(ctx, out);
    pairs<false, false, FS, C>(ctx, out);
  }

  // C: the list is in compact form (PairList), decoded as the rows are walked.
  template <bool EV, bool PerParticle, bool FS, bool C>
  void pairs(const ForceContext<D>& ctx, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const Box<D>& box = ctx.box;
    const std::size_t n = P.size();
    Kernel k;
    k.box = &box;
    k.x = &P.x.data()->front();
    k.off = L.offset.data();
    k.img = L.image.data();
    k.nb = L.j.data();
    k.code = L.code.data();
    k.rowbuf = nullptr;
    k.rowcap = 0;
    k.rc2 = rc2_, k.sig2 = sig2_, k.e4 = 4.0 * eps_, k.e24 = 24.0 * eps_, k.us = ushift_, k.fc = fc_, k.rc = rc_;
    for (int a = 0; a < D; ++a) {
      k.Lp[a] = box.periodic(a) ? box.length(a) : 0.0;
      k.invL[a] = box.periodic(a) ? 1.0 / box.length(a) : 0.0;
    }
    double* pe = PerParticle ? P.field(fields::energy).data() : nullptr;
    // Threads: contiguous ranges of rows with equal pair counts, or with `[run] balance =
    // "measured"` with counts that follow the threads' speeds (RowSplit, parallel.hpp);
    // per-particle energies (sampled steps only) in one thread, so that pe needs no per-thread
    // copies.
    const int T = PerParticle || n < 2048 ? 1 : thread_count();
    split_.split(k.off, n, T, bounds_);
    scratch_.prepare(n, T);
    part_.assign(2 * static_cast<std::size_t>(T), 0.0);
    const bool simd = D == 3 && !PerParticle && cpu_has_avx512();
    if (C && simd) {  // row buffers: the longest row (in words, at least its partners) + 16
      if (L.builds != scanned_ || rowbuf_.size() != static_cast<std::size_t>(T)) {
        std::uint32_t longest = 0;
        for (std::size_t i = 0; i < n; ++i) longest = std::max(longest, L.offset[i + 1] - L.offset[i]);
        rowbuf_.resize(static_cast<std::size_t>(T));
        rowcap_ = longest + 16;
        for (auto& b : rowbuf_) b.assign(2 * rowcap_, 0u);  // offsets of particle 0 until written
        scanned_ = L.builds;
      }
    }
    Vec<D>* f = P.f.data();
#pragma omp parallel num_threads(T) if (T > 1)
    {
      const int t = T > 1 ? thread_index() : 0;
      Vec<D>* ft = scratch_.target(t, f);
      double e = 0, w = 0;
      const std::size_t lo = bounds_[t], hi = bounds_[t + 1];
      Kernel kt = k;
      if (C && simd) kt.rowbuf = rowbuf_[static_cast<std::size_t>(t)].data(), kt.rowcap = rowcap_;
      split_.begin(t);
      if constexpr (D == 3) {
        if (simd) rows_avx512<EV, FS, C>(kt, &ft->front(), lo, hi, e, w);
        else rows<EV, PerParticle, FS, C>(k, ft, pe, lo, hi, e, w);
      } else {
        rows<EV, PerParticle, FS, C>(k, ft, pe, lo, hi, e, w);
      }
      split_.end(t);
      part_[2 * t] = e;
      part_[2 * t + 1] = w;
      if (T > 1) {
#pragma omp barrier
        std::size_t a, b;
        thread_range(n, t, T, a, b);
        scratch_.reduce_and_clear(f, a, b);
      }
    }
    if (T > 1) scratch_.cleared();  // every particle's range was reduced: the buffers are zero
    split_.update(k.off, bounds_);
    if constexpr (EV) {
      double energy = 0, virial = 0;
      for (int t = 0; t < T; ++t) {  // in thread order: reproducible for a fixed count
        energy += part_[2 * t];
        virial += part_[2 * t + 1];
      }
      if (tail_) {
        const double rho = static_cast<double>(n) / box.volume();
        energy += static_cast<double>(n) * tail_energy_per_particle(rho);
        virial += D * box.volume() * tail_pressure(rho);  // p = (2K + W) / (D V)
        if constexpr (PerParticle)
          for (std::size_t i = 0; i < n; ++i) pe[i] += tail_energy_per_particle(rho);
      }
      out.energy += energy;
      out.virial += virial;
    }
  }

  // What the kernels read: positions as x0 y0 z0 x1 ..., the list, the constants.
  struct Kernel {
    const Box<D>* box;
    const double* x;
    const std::uint32_t *off, *img, *nb;
    const std::uint16_t* code;  // compact form
    std::uint32_t* rowbuf;      // compact form, AVX-512 kernel: this thread's two row buffers
    std::size_t rowcap;         // ... of this many entries each
    double rc2, sig2, e4, e24, us, fc, rc;
    double Lp[3] = {0, 0, 0}, invL[3] = {0, 0, 0};  // box length and 1/L on periodic axes, else 0
  };

  // Portable kernel: rows [lo, hi), forces into f (this thread's array).
  template <bool EV, bool PerParticle, bool FS, bool C>
  static void rows(const Kernel& k, Vec<D>* f, double* pe, std::size_t lo, std::size_t hi, double& energy,
                   double& virial) {
    const Vec<D>* x = reinterpret_cast<const Vec<D>*>(k.x);
    const double rc2 = k.rc2, sig2 = k.sig2, e4 = k.e4, e24 = k.e24, us = k.us, fc = k.fc, rc = k.rc;
    // One pair, given the displacement d = x_i - x_j (nearest image).
    auto pair = [&](std::size_t i, std::uint32_t j, const Vec<D>& d, Vec<D>& fi) {
      const double r2 = dot<D>(d, d);
      if (r2 >= rc2) return;
      const double ir2 = 1.0 / r2;
      const double s2 = sig2 * ir2;
      const double s6 = s2 * s2 * s2;
      double fr = e24 * s6 * (2.0 * s6 - 1.0) * ir2;  // |F| / r
      [[maybe_unused]] double r = 0;
      if constexpr (FS) {  // F_fs = F - F(r_c)
        r = std::sqrt(r2);
        fr -= fc / r;
      }
      for (int a = 0; a < D; ++a) {
        fi[a] += fr * d[a];
        f[j][a] -= fr * d[a];
      }
      if constexpr (EV) {
        double u = e4 * s6 * (s6 - 1.0) - us;
        if constexpr (FS) u += (r - rc) * fc;  // - (r - r_c) U'(r_c), U'(r_c) = -|F(r_c)|
        energy += u;
        virial += fr * r2;
        if constexpr (PerParticle) {
          pe[i] += 0.5 * u;
          pe[j] += 0.5 * u;
        }
      }
    };
    for (std::size_t i = lo; i < hi; ++i) {
      const Vec<D> xi = x[i];
      Vec<D> fi{};
      std::uint32_t base = PairList::start(i);  // compact form: the base of the offsets
      for (std::uint32_t q = k.off[i]; q < k.img[i];) {  // plain differences
        std::uint32_t j;
        if constexpr (C) j = PairList::decode(k.code, q, base);
        else j = k.nb[q++];
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = xi[a] - x[j][a];
        pair(i, j, d, fi);
      }
      base = PairList::start(i);
      for (std::uint32_t q = k.img[i]; q < k.off[i + 1];) {  // across a periodic face
        std::uint32_t j;
        if constexpr (C) j = PairList::decode(k.code, q, base);
        else j = k.nb[q++];
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = xi[a] - x[j][a];
        k.box->minimum_image(d);
        pair(i, j, d, fi);
      }
      for (int a = 0; a < D; ++a) f[i][a] += fi[a];
    }
  }

#if MODMD_LJ_AVX512
  // AVX-512 kernel (3D): 8 partners at a time. Their positions come with one 256-bit load each
  // and a transpose (cheaper than three gathers), the forces on them go back the same way (the
  // 8 indices of a chunk are distinct: one row of a half list). Lanes beyond the cutoff are
  // masked, so there is no branch per pair. Measured alternatives: gathers + scatters, and
  // scalar updates of the partners through a stack buffer (docs/performance.md).
  // Compact form: each row is first decoded into a buffer of offsets 3j (decode_row), then the
  // same chunk loop runs over it (docs/performance.md: in.lj +8 %, 2.56e5 atoms +2 % against
  // the plain list; decoding chunk by chunk inside the loop put the running sum on the path of
  // every chunk's loads, +17 %).
  template <bool EV, bool FS, bool C>
  __attribute__((target("avx512f,avx512dq,avx512vl"))) static void rows_avx512(const Kernel& k, double* F,
                                                                               std::size_t lo, std::size_t hi,
                                                                               double& energy, double& virial) {
    const double* X = k.x;
    const __m512d rc2 = _mm512_set1_pd(k.rc2), sig2 = _mm512_set1_pd(k.sig2), e4 = _mm512_set1_pd(k.e4),
                  e24 = _mm512_set1_pd(k.e24), us = _mm512_set1_pd(k.us), fc = _mm512_set1_pd(k.fc),
                  rc = _mm512_set1_pd(k.rc), one = _mm512_set1_pd(1.0), two = _mm512_set1_pd(2.0),
                  zero = _mm512_setzero_pd();
    const __m512d Lx = _mm512_set1_pd(k.Lp[0]), Ly = _mm512_set1_pd(k.Lp[1]), Lz = _mm512_set1_pd(k.Lp[2]);
    const __m512d ix = _mm512_set1_pd(k.invL[0]), iy = _mm512_set1_pd(k.invL[1]), iz = _mm512_set1_pd(k.invL[2]);
    __m512d en = zero, vir = zero;
    // compact form: two row buffers of this thread (longest row + 16 each); row i + 1 is
    // decoded before row i is computed, so that the vector stores of the decoding are done
    // before the chunk loop reads their lanes as scalars (a read right after them waits for
    // store forwarding; decoding each row just before its loop cost in.lj +20 %)
    std::uint32_t* const buf[2] = {k.rowbuf, k.rowbuf + k.rowcap};
    std::uint32_t split[2] = {0, 0}, total[2] = {0, 0};
    if constexpr (C) {
      if (lo < hi) decode_row(k, lo, buf[lo & 1], split[lo & 1], total[lo & 1]);
    }
    for (std::size_t i = lo; i < hi; ++i) {
      const __m512d xi = _mm512_set1_pd(X[3 * i]), yi = _mm512_set1_pd(X[3 * i + 1]), zi = _mm512_set1_pd(X[3 * i + 2]);
      __m512d fx = zero, fy = zero, fz = zero;
      std::uint32_t q0 = k.off[i], qi = k.img[i], q1 = k.off[i + 1];
      if constexpr (C) {  // from here on q counts decoded partners in the row's buffer
        if (i + 1 < hi) decode_row(k, i + 1, buf[(i + 1) & 1], split[(i + 1) & 1], total[(i + 1) & 1]);
        q0 = 0, qi = split[i & 1], q1 = total[i & 1];
        // The leading edge of the partner window: the row's last plain partner lies in the
        // stencil's farthest run, whose particles no earlier row has touched (in a large system
        // they come from memory). Its position and force a few particles further on are
        // fetched now, one line each, for the rows that follow (forces -2.3 % at 10^6 atoms,
        // -1.9 % at 10^7: docs/performance.md, session 17; prefetching more runs' edges, or
        // every partner of the next row, was slower).
        if (qi) {
          const std::uint32_t edge = buf[i & 1][qi - 1] + 24;  // 8 particles on
          _mm_prefetch(reinterpret_cast<const char*>(X + edge), _MM_HINT_T0);
          _mm_prefetch(reinterpret_cast<const char*>(F + edge), _MM_HINT_T0);
        }
      }
      const std::uint32_t* const nb = C ? buf[i & 1] : k.nb;
      for (std::uint32_t q = q0; q < q1; q += 8) {
        const std::uint32_t rem = q1 - q;
        const __mmask8 m = rem >= 8 ? __mmask8(0xFF) : __mmask8((1u << rem) - 1u);
        // the compact form's buffer holds offsets already, and every entry of it (also past
        // the row) is the offset of some particle: the chunk is read in place
        std::uint32_t jb[8];
        if constexpr (!C) avx512::partner_offsets(nb + q, rem, jb);
        const std::uint32_t(&jl)[8] = C ? *reinterpret_cast<const std::uint32_t(*)[8]>(nb + q) : jb;
        const bool across = q + 8 > qi;
        __m512d dx, dy, dz;
        avx512::load_xyz(X, jl, dx, dy, dz);
        dx = _mm512_sub_pd(xi, dx);
        dy = _mm512_sub_pd(yi, dy);
        dz = _mm512_sub_pd(zi, dz);
        if (across) {  // the chunk reaches the partners across a periodic face
          constexpr int rnd = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
          dx = _mm512_fnmadd_pd(Lx, _mm512_roundscale_pd(_mm512_mul_pd(dx, ix), rnd), dx);
          dy = _mm512_fnmadd_pd(Ly, _mm512_roundscale_pd(_mm512_mul_pd(dy, iy), rnd), dy);
          dz = _mm512_fnmadd_pd(Lz, _mm512_roundscale_pd(_mm512_mul_pd(dz, iz), rnd), dz);
        }
        const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
        const __mmask8 c = _mm512_mask_cmp_pd_mask(m, r2, rc2, _CMP_LT_OQ);
        if (!c) continue;
        const __m512d ir2 = _mm512_maskz_div_pd(c, one, r2);
        const __m512d s2 = _mm512_mul_pd(sig2, ir2);
        const __m512d s6 = _mm512_mul_pd(_mm512_mul_pd(s2, s2), s2);
        __m512d fr = _mm512_mul_pd(_mm512_mul_pd(e24, s6), _mm512_mul_pd(_mm512_fmsub_pd(two, s6, one), ir2));
        __m512d r = zero;
        if constexpr (FS) {
          r = _mm512_maskz_sqrt_pd(c, r2);
          fr = _mm512_mask_sub_pd(fr, c, fr, _mm512_maskz_div_pd(c, fc, r));
        }
        // (zero outside c, exactly: subtract_xyz writes every lane)
        const __m512d gx = _mm512_maskz_mul_pd(c, fr, dx), gy = _mm512_maskz_mul_pd(c, fr, dy), gz = _mm512_maskz_mul_pd(c, fr, dz);
        fx = _mm512_add_pd(fx, gx);
        fy = _mm512_add_pd(fy, gy);
        fz = _mm512_add_pd(fz, gz);
        avx512::subtract_xyz(F, jl, gx, gy, gz);  // Newton's third law (g = 0 outside c)
        if constexpr (EV) {
          __m512d u = _mm512_maskz_sub_pd(c, _mm512_mul_pd(_mm512_mul_pd(e4, s6), _mm512_sub_pd(s6, one)), us);
          if constexpr (FS) u = _mm512_mask3_fmadd_pd(_mm512_sub_pd(r, rc), fc, u, c);  // lanes beyond r_c keep u = 0
          en = _mm512_add_pd(en, u);
          vir = _mm512_fmadd_pd(fr, r2, vir);
        }
      }
      F[3 * i] += _mm512_reduce_add_pd(fx);
      F[3 * i + 1] += _mm512_reduce_add_pd(fy);
      F[3 * i + 2] += _mm512_reduce_add_pd(fz);
    }
    if constexpr (EV) {
      energy += _mm512_reduce_add_pd(en);
      virial += _mm512_reduce_add_pd(vir);
    }
  }
  // Partners of words [q, q1) of one part of row i, as offsets 3j into out (which has 8
  // spare entries); returns their number. 8 words at a time: the partners before the first
  // escape among them are the base plus each word (no running sum: the words of a chunk are
  // independent), then the escape (its 32-bit partner, which moves the base), and the next
  // chunk starts after it. (An escape is where a row crosses into another pencil or a periodic
  // face.)
  // Row r into b: its plain part, then the part across a face from `split` on.
  __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) static inline void decode_row(
      const Kernel& k, std::size_t r, std::uint32_t* b, std::uint32_t& split, std::uint32_t& total) {
    split = decode_part(k.code, k.off[r], k.img[r], r, b);
    total = split + decode_part(k.code, k.img[r], k.off[r + 1], r, b + split);
    // the 8 entries after the row: the chunk loop reads them (masked lanes), and decode_part
    // may have left words that are no partners' there; r's own offset instead
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(b + total), _mm256_set1_epi32(static_cast<int>(3 * r)));
  }
  __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) static inline std::uint32_t decode_part(
      const std::uint16_t* code, std::uint32_t q, std::uint32_t q1, std::size_t i, std::uint32_t* out) {
    const __m256i esc = _mm256_set1_epi32(static_cast<std::int16_t>(PairList::escape));
    std::uint32_t base = PairList::start(i);
    __m256i bv = _mm256_set1_epi32(static_cast<int>(base));
    std::uint32_t n = 0;
    // (a chunk's lanes from the first escape on are stored too, and overwritten by what comes
    // after them; decode_row overwrites those past the row's end)
    while (q < q1) {
      const std::uint32_t cnt = q1 - q < 8 ? q1 - q : 8;
      // a plain load (the list keeps 8 spare words at its end, so it never leaves the list)
      const __m256i w = _mm256_cvtepi16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(code + q)));
      const unsigned e = _mm256_cmpeq_epi32_mask(w, esc) & ((1u << cnt) - 1u);
      const std::uint32_t take = e ? static_cast<std::uint32_t>(__builtin_ctz(e)) : cnt;
      const __m256i j = _mm256_add_epi32(bv, w);
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + n), _mm256_add_epi32(_mm256_slli_epi32(j, 1), j));
      q += take;
      n += take;
      if (e) {  // the escape and its partner (three words)
        const std::uint32_t p = PairList::decode(code, q, base);  // (q advances by 3, base moves)
        out[n++] = 3 * p;
        bv = _mm256_set1_epi32(static_cast<int>(base));
      }
    }
    return n;
  }
#else
  template <bool EV, bool FS, bool C>
  static void rows_avx512(const Kernel& k, double* F, std::size_t lo, std::size_t hi, double& e, double& w) {
    rows<EV, false, FS, C>(k, reinterpret_cast<Vec<D>*>(F), nullptr, lo, hi, e, w);
  }
#endif

  std::vector<std::size_t> bounds_;
  RowSplit split_;
  std::vector<std::vector<std::uint32_t>> rowbuf_;  // per thread (compact form, AVX-512)
  std::uint64_t scanned_ = ~std::uint64_t{0};        // the list build rowbuf_ was sized for
  std::size_t rowcap_ = 0;
  ForceScratch<D> scratch_;
  std::vector<double> part_;
  double eps_, sigma_, rc_;
  bool shift_, tail_, fshift_ = false;
  double rc2_, sig2_, ushift_, fc_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "lennard-jones", modmd::Kind::Force, "1.0",
    "12-6 Lennard-Jones pair force: truncated, shifted or force-shifted at the cutoff, optional tail corrections",
    {modmd::positive(modmd::param_float("epsilon", 1.0, "energy", "depth of the potential well")),
     modmd::positive(modmd::param_float("sigma", 1.0, "length", "distance at which U = 0")),
     modmd::positive(modmd::param_float("cutoff", 2.5, "length", "interaction cutoff r_c")),
     modmd::param_bool("shift", false, "subtract U(r_c) so that the energy is continuous at the cutoff"),
     modmd::optional_param(modmd::param_string(
         "variant", std::nullopt, "truncated, shifted (= shift true) or force-shifted (U and F continuous at r_c)",
         {"truncated", "shifted", "force-shifted"})),
     modmd::param_bool("tail_correction", false,
                       "add the homogeneous-fluid tail corrections to energy and pressure")},
    modmd::factory2<LennardJones>(), modmd::factory3<LennardJones>()})
