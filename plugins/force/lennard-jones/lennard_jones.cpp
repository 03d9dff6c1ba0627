// Lennard-Jones pair force, U(r) = 4 eps [(sigma/r)^12 - (sigma/r)^6] for r < r_c (docs/lj.md),
// truncated, shifted by U(r_c), or force-shifted, U_fs(r) = U(r) - U(r_c) - (r - r_c) U'(r_c)
// (Allen & Tildesley, 2nd ed., sec. 2.8 and 5.2.3; Toxvaerd & Dyre, J. Chem. Phys. 134, 081102
// (2011)), with the homogeneous-fluid tail corrections as an option for the truncated variant
// (they assume the full potential beyond r_c and the unmodified one inside).
#include <cmath>
#include <string>
#include <modmd/pair.hpp>

namespace {
using namespace modmd;

// ForceShifted: a separate instantiation, so that the other variants pay no square root.
template <bool ForceShifted>
class LennardJones {
 public:
  explicit LennardJones(const Params& p)
      : eps_(p.number("epsilon")), sigma_(p.number("sigma")), rc_(p.number("cutoff")), tail_(p.boolean("tail_correction")) {
    const std::string& variant = p.string("variant");
    if (tail_ && variant != "truncated")
      throw ParamError("tail_correction", "tail corrections need variant = \"truncated\", not \"" + variant +
                                              "\": they add the full potential's part beyond r_c, which completes "
                                              "only the unmodified potential inside r_c; the " + variant +
                                              " potential differs from it there (by " +
                                              (variant == "shifted" ? "-U(r_c)" : "-U(r_c) - (r - r_c) U'(r_c)") +
                                              " per pair), which they do not correct; use variant = \"truncated\" "
                                              "or tail_correction = false");
    const double sr6 = std::pow(sigma_ / rc_, 6);
    sig2_ = sigma_ * sigma_;
    e4_ = 4.0 * eps_;
    e24_ = 24.0 * eps_;
    ushift_ = variant != "truncated" ? 4.0 * eps_ * sr6 * (sr6 - 1.0) : 0.0;
    fc_ = ForceShifted ? 24.0 * eps_ * sr6 * (2.0 * sr6 - 1.0) / rc_ : 0.0;  // |F(r_c)|
  }
  double cutoff() const { return rc_; }

  template <class P>
  void operator()(P& p) const {
    const auto ir2 = 1.0 / p.r2;
    const auto s2 = sig2_ * ir2;
    const auto s6 = s2 * s2 * s2;
    auto fr = e24_ * s6 * (2.0 * s6 - 1.0) * ir2;  // |F| / r
    auto u = e4_ * s6 * (s6 - 1.0) - ushift_;
    if constexpr (ForceShifted) {  // F_fs = F - F(r_c); U_fs = U - U(r_c) + (r - r_c) |F(r_c)|
      const auto r = pair::sqrt(p.r2);
      fr = fr - fc_ / r;
      u = u + (r - rc_) * fc_;
    }
    p.force = fr;
    p.energy = u;
  }

  // Tail corrections for a homogeneous fluid of density rho: per particle
  // e = (rho/2) int_rc^inf U(r) S_D(r) dr, pressure p = -(rho^2 / 2D) int_rc^inf r U'(r) S_D(r) dr.
  template <int D>
  void corrections(const Particles<D>& P, const Box<D>& box, ForceResult& out, double* per_particle) const {
    if (!tail_) return;
    const double n = static_cast<double>(P.size()), rho = n / box.volume();
    const double e = tail_energy<D>(rho);
    out.energy += n * e;
    out.virial += D * box.volume() * tail_pressure<D>(rho);  // p = (2K + W) / (D V)
    if (per_particle)
      for (std::size_t i = 0; i < P.size(); ++i) per_particle[i] += e;
  }

  static bool force_shifted(const Params& p) { return p.string("variant") == "force-shifted"; }

 private:
  template <int D>
  double tail_energy(double rho) const {
    const double s = sigma_ / rc_;
    if constexpr (D == 3) return (8.0 / 3.0) * M_PI * rho * eps_ * std::pow(sigma_, 3) * (std::pow(s, 9) / 3.0 - std::pow(s, 3));
    return M_PI * rho * eps_ * sig2_ * (0.4 * std::pow(s, 10) - std::pow(s, 4));
  }
  template <int D>
  double tail_pressure(double rho) const {
    const double s = sigma_ / rc_;
    if constexpr (D == 3)
      return (16.0 / 3.0) * M_PI * rho * rho * eps_ * std::pow(sigma_, 3) * (2.0 / 3.0 * std::pow(s, 9) - std::pow(s, 3));
    return M_PI * rho * rho * eps_ * sig2_ * (2.4 * std::pow(s, 10) - 3.0 * std::pow(s, 4));
  }

  double eps_, sigma_, rc_;
  bool tail_;
  double sig2_ = 0, e4_ = 0, e24_ = 0, ushift_ = 0, fc_ = 0;
};

template <int D>
Component* make(const Params& p) {
  if (LennardJones<true>::force_shifted(p)) return new pair::PairForce<D, LennardJones<true>>(p);
  return new pair::PairForce<D, LennardJones<false>>(p);
}
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "lennard-jones", modmd::Kind::Force, "1.0",
    "12-6 Lennard-Jones pair force: truncated, shifted or force-shifted at the cutoff, optional tail corrections",
    {modmd::positive(modmd::param_float("epsilon", 1.0, "energy", "depth of the potential well")),
     modmd::positive(modmd::param_float("sigma", 1.0, "length", "distance at which U = 0")),
     modmd::positive(modmd::param_float("cutoff", 2.5, "length", "interaction cutoff r_c")),
     modmd::param_string("variant", "truncated",
                         "truncated (U and F cut off at r_c), shifted (U(r_c) subtracted: U continuous at r_c) or "
                         "force-shifted (U and F continuous at r_c)",
                         {"truncated", "shifted", "force-shifted"}),
     modmd::param_bool("tail_correction", false,
                       "add the homogeneous-fluid tail corrections to energy and pressure (variant truncated only)"),
     modmd::removed_param("shift", "write variant = \"shifted\" for shift = true; shift = false is variant = "
                                   "\"truncated\", the default")},
    &make<2>, &make<3>})
