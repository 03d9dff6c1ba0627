// Hysteretic capillary bridges between wet grains (docs/wet-granular.md). For two particles of
// radii R_a, R_b at distance r, xi = r / (R_a + R_b); the radial force (positive = repulsive) of a
// bridged pair is
//   F(xi) = f0 [xi^-13 - (xi - 1) / ((xi0 - 1) xi0^13) - 1]
// up to rupture at xi > rupture ("harmonic": linear attraction); "constant" uses it up to xi0 and
// F = -f0 from there to rupture. Hysteresis: a bridge forms when the pair touches (xi <= 1) and
// ruptures beyond the rupture distance; an unbridged pair feels nothing. While bridged the force
// is conservative with U_b(xi) = -(R_a + R_b) int_1^xi F dxi' (U_b = 0 at contact):
//   U_b = S f0 [(xi^-12 - 1)/12 + (xi - 1)^2 / (2 c) + (xi - 1)],  c = (xi0 - 1) xi0^13,
// (constant model beyond xi0: U_b(xi0) + S f0 (xi - xi0)). A rupture, detected at the first
// accepted step beyond R_c, dissipates the stored energy at the middle of that step (event());
// a bridge formed at an overlap xi < 1 starts with U_b(xi) > 0, booked as a negative
// dissipation. So kinetic + bridge + dissipated energy is conserved up to integration error.
#include <cmath>
#include <modmd/pair.hpp>

namespace {
using namespace modmd;

enum class Model { Harmonic, Constant };

template <Model M>
class CapillaryBridge {
 public:
  static constexpr bool bonded = true;
  static constexpr unsigned inputs = pair::radius;
  static constexpr const char* energy_field = "bridge_energy";

  explicit CapillaryBridge(const Params& p) : radius_(p.has("radius") ? p.number("radius") : 0.0) {
    f0_ = p.number("f0");
    xi0_ = p.has("xi0") ? p.number("xi0") : (M == Model::Constant ? 1.05 : 1.02);
    rupture_ = p.number("rupture");
    if (!(xi0_ > 1.0)) throw ParamError("xi0", "must be > 1 (the force is -f0 at xi0, beyond contact)");
    if (!(rupture_ > 1.0)) throw ParamError("rupture", "must be > 1 (bridges rupture beyond contact)");
    if (M == Model::Constant && xi0_ > rupture_) throw ParamError("xi0", "the constant model needs xi0 <= rupture");
    c_ = (xi0_ - 1.0) * std::pow(xi0_, 13);
    inv_c_ = 1.0 / c_;
    u0_ = shape(xi0_);
  }
  static Model model(const Params& p) { return p.string("model") == "constant" ? Model::Constant : Model::Harmonic; }

  double radius() const { return radius_; }
  template <int D>
  void setup(const SetupContext<D>& ctx) {
    double rmax = radius_;
    if (radius_ <= 0)
      for (double R : ctx.particles.field(fields::radius)) rmax = std::max(rmax, R);
    cutoff_ = rupture_ * 2.0 * rmax;
  }
  double cutoff() const { return cutoff_; }
  double rupture(double Ri, double Rj) const { return rupture_ * (Ri + Rj); }

  // At an accepted state: a bridge ruptures beyond R_c, a pair that touches forms one.
  template <class P>
  auto bond(const P& p) const {
    const auto S = p.radius_i + p.radius_j, S2 = S * S;
    return pair::select_mask(p.bonded, p.r2 <= rupture_ * rupture_ * S2, p.r2 <= S2);
  }
  // Only bridged pairs feel a force (at a trial state up to R_c; they rupture at the next
  // accepted step).
  template <class P>
  auto interacts(const P& p) const {
    const auto S = p.radius_i + p.radius_j;
    return p.bonded & (p.r2 <= rupture_ * rupture_ * (S * S));
  }
  template <class P>
  void operator()(P& p) const {
    // xi = r / S and 1 / r from one square root and one division: t = 1 / (S r)
    const auto S = p.radius_i + p.radius_j;
    const auto t = 1.0 / (S * pair::sqrt(p.r2));
    const auto inv_r = S * t;
    const auto xi = p.r2 * t, xinv = S * inv_r;
    const auto x2 = xinv * xinv, x4 = x2 * x2, x12 = x4 * x4 * x4;
    auto F = f0_ * (x12 * xinv - (xi - 1.0) * inv_c_ - 1.0);
    auto U = S * f0_ * ((x12 - 1.0) / 12.0 + (xi - 1.0) * (xi - 1.0) * (0.5 * inv_c_) + (xi - 1.0));
    if constexpr (M == Model::Constant) {
      const auto beyond = xi > xi0_;
      F = pair::select(beyond, -f0_, F);
      U = pair::select(beyond, S * f0_ * (u0_ + (xi - xi0_)), U);
    }
    p.force = F * inv_r;
    p.energy = U;
  }

  // Formation: the stored energy of an overlap appears from nothing (booked as -U_b). Rupture:
  // U_b at the middle of the step that crossed R_c, r - (dr/dt) dt / 2.
  template <int D>
  double event(const pair::Event<D>& e) const {
    const double S = e.radius_i + e.radius_j;
    if (e.formed) return -potential(e.r / S, S);
    const double rdot = dot<D>(e.dv, e.d) / e.r;
    return potential((e.r - 0.5 * rdot * e.dt) / S, S);
  }

 private:
  double shape(double x) const {  // U_b / (S f0)
    const double x2 = 1.0 / (x * x), x4 = x2 * x2, x12 = x4 * x4 * x4;
    return (x12 - 1.0) / 12.0 + (x - 1.0) * (x - 1.0) / (2.0 * c_) + (x - 1.0);
  }
  double potential(double xi, double S) const {
    if (M == Model::Constant && xi > xi0_) return S * f0_ * (u0_ + (xi - xi0_));
    return S * f0_ * shape(xi);
  }

  double radius_, f0_ = 0, xi0_ = 0, rupture_ = 0, c_ = 0, inv_c_ = 0, u0_ = 0, cutoff_ = 0;
};

template <int D>
Component* make(const Params& p) {
  if (CapillaryBridge<Model::Constant>::model(p) == Model::Constant)
    return new pair::PairForce<D, CapillaryBridge<Model::Constant>>(p);
  return new pair::PairForce<D, CapillaryBridge<Model::Harmonic>>(p);
}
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
    &make<2>, &make<3>})
