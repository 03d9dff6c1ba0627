// Hysteretic capillary bridges with the force of Willett, Adams, Johnson & Seville (2000,
// Langmuir 16, 9396), closed-form approximation for a pendular bridge between spheres (their
// eq. 12 form): for a gap s = r - R_i - R_j and the half-separation S = s / 2,
//   F_cap(s) = 2 pi R gamma cos(theta) / (1 + 2.1 S* + 10 S*^2),  S* = S sqrt(R / V)
//            = 2 pi R gamma cos(theta) / (1 + 1.05 s* + 2.5 s*^2),  s* = s sqrt(R / V),
// attractive, with R = 2 R_i R_j / (R_i + R_j) (Derjaguin, as Willett et al. use for unequal
// spheres; R for equal ones). At overlap (s <= 0) the capillary force stays at its contact value
// and a Hertz core F = (4/3) E* sqrt(R_eff) (-s)^(3/2), R_eff = R_i R_j / (R_i + R_j), repels.
// Hysteresis as capillary-bridge: a bridge forms when the pair touches (s <= 0) and ruptures at
// the first accepted step with s > s_c = (1 + theta/2) V^(1/3) (Lian, Thornton & Adams 1993,
// J. Colloid Interface Sci. 161, 138); an unbridged pair feels only the core. Stored energy
// (zero at contact), with x = s sqrt(R/V) / 2, a = 2.1, b = 10, w = sqrt(4b - a^2):
//   U_b(s) = int_0^s F_cap = (2 pi R gamma cos(theta) / q) (2 / w) [atan((2 b x + a) / w) - atan(a / w)],
//   q = sqrt(R/V) / 2, for s > 0;  U_b(s) = 2 pi R gamma cos(theta) s for s <= 0;
// plus U_core = (8/15) E* sqrt(R_eff) (-s)^(5/2) at overlap. A rupture dissipates U_b (at the
// middle of the step that crossed s_c, as capillary-bridge does); a bridge formed at an overlap
// starts at U_b(s) < 0, booked as a (positive) dissipation. K + U + dissipated is conserved.
#include <algorithm>
#include <cmath>
#include <modmd/pair.hpp>
#include <numbers>

namespace {
using namespace modmd;

constexpr double kA = 2.1, kB = 10.0;

class WillettBridge {
 public:
  static constexpr bool bonded = true;
  static constexpr unsigned inputs = pair::radius;
  static constexpr const char* energy_field = "bridge_energy";

  explicit WillettBridge(const Params& p) : radius_(p.has("radius") ? p.number("radius") : 0.0) {
    const double theta = p.number("contact_angle");
    const double V = p.number("volume");
    sc_ = (1.0 + 0.5 * theta) * std::cbrt(V);
    a_scale_ = 2.0 * std::numbers::pi * p.number("surface_tension") * std::cos(theta);
    q_scale_ = 0.5 / std::sqrt(V);
    kc_scale_ = 4.0 / 3.0 * p.number("modulus") * std::sqrt(0.5);
    if (!(std::cos(theta) > 0)) throw ParamError("contact_angle", "must be below pi/2 (radians) for an attractive bridge");
  }
  double radius() const { return radius_; }
  template <int D>
  void setup(const SetupContext<D>& ctx) {
    double rmax = radius_;
    if (radius_ <= 0)
      for (double R : ctx.particles.field(fields::radius)) rmax = std::max(rmax, R);
    cutoff_ = 2.0 * rmax + sc_;
  }
  double cutoff() const { return cutoff_; }
  double rupture(double Ri, double Rj) const { return Ri + Rj + sc_; }

  // At an accepted state: a bridge ruptures beyond s_c, a pair that touches forms one.
  template <class P>
  auto bond(const P& p) const {
    const auto S = p.radius_i + p.radius_j;
    return pair::select_mask(p.bonded, p.r2 <= (S + sc_) * (S + sc_), p.r2 <= S * S);
  }
  // The core acts on every overlapping pair, the bridge up to s_c (at a trial state; it ruptures
  // at the next accepted step).
  template <class P>
  auto interacts(const P& p) const {
    const auto S = p.radius_i + p.radius_j;
    return pair::select_mask(p.bonded, p.r2 <= (S + sc_) * (S + sc_), p.r2 < S * S);
  }
  template <class P>
  void operator()(P& p) const {
    const auto S = p.radius_i + p.radius_j;
    const auto r = pair::sqrt(p.r2), s = r - S;
    const auto c = coefficients(p.radius_i, p.radius_j, S);
    const auto overlap = s <= 0.0;
    const auto delta = pair::select(overlap, -s, 0.0);
    const auto x = c.q * pair::select(overlap, 0.0, s);
    const auto A = pair::select(p.bonded, c.A, 0.0);
    // core (overlap) and bridge A / den; positive = repulsive; one division for both over r
    const auto Fcore = c.kc * delta * pair::sqrt(delta);
    const auto den = pair::select(overlap, 1.0, 1.0 + x * (kA + kB * x));
    p.force = (Fcore * den - A) / (den * r);
    const auto ub = pair::select(overlap, A * s, A / c.q * (2.0 / w_) * (pair::atan((2.0 * kB * x + kA) / w_) - at0_));
    p.energy = ub + 0.4 * c.kc * delta * delta * pair::sqrt(delta);
  }

  // Formation at contact: U_b(s) = A s <= 0 (booked as -U_b). Rupture: U_b at the middle of the
  // step that crossed s_c, from the separation speed (the formula continued past s_c).
  template <int D>
  double event(const pair::Event<D>& e) const {
    const auto c = coefficients(e.radius_i, e.radius_j, e.radius_i + e.radius_j);
    const double s = e.r - (e.radius_i + e.radius_j);
    if (e.formed) return -ubridge(c, s);
    const double rdot = dot<D>(e.dv, e.d) / e.r;
    return ubridge(c, s - 0.5 * rdot * e.dt);
  }

 private:
  // Per pair, from one square root of R (Derjaguin) and one division by S = R_i + R_j: the contact
  // force A = 2 pi R gamma cos(theta), q = sqrt(R / V) / 2, core stiffness kc = (4/3) E* sqrt(R_eff)
  // with R_eff = R / 2.
  template <class T>
  struct Coefficients {
    T A, q, kc;
  };
  template <class T>
  Coefficients<T> coefficients(const T& Ri, const T& Rj, const T& S) const {
    const T Rd = 2.0 * Ri * Rj / S, sqrt_Rd = pair::sqrt(Rd);
    return {a_scale_ * Rd, q_scale_ * sqrt_Rd, kc_scale_ * sqrt_Rd};
  }
  double ubridge(const Coefficients<double>& c, double s) const {  // stored capillary energy, zero at contact
    if (s <= 0) return c.A * s;
    const double x = c.q * s;
    return c.A / c.q * (2.0 / w_) * (std::atan((2.0 * kB * x + kA) / w_) - at0_);
  }

  double radius_, sc_ = 0, a_scale_ = 0, q_scale_ = 0, kc_scale_ = 0, cutoff_ = 0;
  double w_ = std::sqrt(4.0 * kB - kA * kA), at0_ = std::atan(kA / std::sqrt(4.0 * kB - kA * kA));
};
}  // namespace

MODMD_PAIR_PLUGIN(
    WillettBridge, "willett-bridge", "1.0",
    "hysteretic capillary bridges with the Willett et al. (2000) force from liquid volume, surface tension and "
    "contact angle; rupture at (1 + theta/2) V^(1/3); Hertz core",
    {modmd::positive(modmd::param_float("volume", 0.01, "length^3", "liquid volume V of one bridge")),
     modmd::positive(modmd::param_float("surface_tension", 0.5 / std::numbers::pi, "energy/length^2",
                                        "surface tension gamma (default 1/(2 pi): force 1 at contact for R = 1)")),
     modmd::param_float("contact_angle", 0.0, "radian", "contact angle theta in radians, 0 <= theta < pi/2", 0.0,
                        0.5 * std::numbers::pi),
     modmd::positive(modmd::param_float("modulus", 1000.0, "energy/length^3",
                                        "effective modulus E* of the Hertz core (4/3) E* sqrt(R_eff) delta^(3/2)")),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))})
