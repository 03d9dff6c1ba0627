// Lennard-Jones pair force (digest section 6): U(r) = 4 eps [(sigma/r)^12 - (sigma/r)^6] for
// r < r_c in three variants: truncated (the thesis), shifted by U(r_c) so that the energy is
// continuous at the cutoff, and force-shifted, U_fs(r) = U(r) - U(r_c) - (r - r_c) U'(r_c), whose
// force also goes to zero at r_c (Allen & Tildesley, 2nd ed., sec. 2.8, 5.2.3; Toxvaerd & Dyre,
// J. Chem. Phys. 134, 081102 (2011)). The standard tail corrections for energy and pressure of the
// truncated potential are optional (not for force-shifted, whose difference from the full
// potential is not confined to r > r_c).
#include <cmath>
#include <modmd/plugin.hpp>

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
    if (req.per_particle_energy) return pairs<true, true, FS>(ctx, out);
    if (req.energy || req.virial) return pairs<true, false, FS>(ctx, out);
    pairs<false, false, FS>(ctx, out);
  }

  template <bool EV, bool PerParticle, bool FS>
  void pairs(const ForceContext<D>& ctx, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const Box<D>& box = ctx.box;
    const Vec<D>* x = P.x.data();
    Vec<D>* f = P.f.data();
    const std::uint32_t* off = L.offset.data();
    const std::uint32_t* nb = L.j.data();
    double* pe = PerParticle ? P.field(fields::energy).data() : nullptr;
    const std::size_t n = P.size();
    const double rc2 = rc2_, sig2 = sig2_, e4 = 4.0 * eps_, e24 = 24.0 * eps_, us = ushift_, fc = fc_, rc = rc_;
    double energy = 0, virial = 0;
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
      for (int k = 0; k < D; ++k) {
        fi[k] += fr * d[k];
        f[j][k] -= fr * d[k];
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
    const std::uint32_t* img = L.image.data();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> xi = x[i];
      Vec<D> fi{};
      for (std::uint32_t q = off[i]; q < img[i]; ++q) {  // plain differences
        const std::uint32_t j = nb[q];
        Vec<D> d;
        for (int k = 0; k < D; ++k) d[k] = xi[k] - x[j][k];
        pair(i, j, d, fi);
      }
      for (std::uint32_t q = img[i]; q < off[i + 1]; ++q) {  // across a periodic face
        const std::uint32_t j = nb[q];
        Vec<D> d;
        for (int k = 0; k < D; ++k) d[k] = xi[k] - x[j][k];
        box.minimum_image(d);
        pair(i, j, d, fi);
      }
      for (int k = 0; k < D; ++k) f[i][k] += fi[k];
    }
    if constexpr (EV) {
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
