// Hertz contact between elastic spheres (Hertz 1882; Johnson, Contact Mechanics, 1985, ch. 4), with
// optional viscoelastic damping of the Kuwabara-Kono form (Kuwabara & Kono 1987; Brilliantov,
// Spahn, Hertzsch & Poeschel 1996, Phys. Rev. E 53, 5382). For radii R_i, R_j at distance r:
//   overlap delta = R_i + R_j - r (contact while delta > 0), R_eff = R_i R_j / (R_i + R_j),
//   F_el = (4/3) E* sqrt(R_eff) delta^(3/2),  U_el = (8/15) E* sqrt(R_eff) delta^(5/2),
//   F_d  = -gamma_n sqrt(delta) v_n,          v_n = (v_i - v_j) . (x_i - x_j) / r,
// radial force F_el + F_d (positive = repulsive), no cohesion, no tangential force. The damped
// force can pull briefly while the grains separate (v_n > 0 at small delta).
// Contacts are the pair layer's bonds: a contact begins at the first accepted step with
// delta > 0 and ends at the first with delta <= 0. They are what the `bridges` analyzer counts
// (fields "bridges", "bridge_energy" = U_el, "dissipated_energy"); the force itself is a function
// of the state (also at trial stages). The energy the damping removes is booked at every accepted
// step: the work of the damping force computed there over the two half kicks of a
// kick-drift-kick integrator, dt F_d . v(t + dt), with v(t + dt) estimated from this force's own
// pair forces. Summed over the pairs that is
//   dt sum_pairs gamma sqrt(delta) v_n^2 + (dt^2 / 2) sum_i (F_i / m_i) . G_i,
// F_i this force on particle i and G_i = sum_j gamma sqrt(delta_ij) v_n,ij n_ij its damping part
// (with the sign of a repulsion): particle i gets the first sum's half of each of its pairs and
// its own term of the second, so that K + U_el + dissipated is conserved up to integration error.
#include <cmath>
#include <modmd/pair.hpp>

namespace {
using namespace modmd;

class Hertz {
 public:
  static constexpr bool bonded = true;
  static constexpr unsigned inputs = pair::radius | pair::velocity;
  static constexpr const char* energy_field = "bridge_energy";
  // at accepted steps with damping: 0: sum of gamma sqrt(delta) v_n^2 / 2; 1..3: G; 4..6: F
  static constexpr int extras = 7;

  explicit Hertz(const Params& p)
      : E_(p.number("modulus")), gamma_(p.number("damping")), radius_(p.has("radius") ? p.number("radius") : 0.0) {
    if (!std::isfinite(E_)) throw ParamError("modulus", "must be finite");
    if (!std::isfinite(gamma_)) throw ParamError("damping", "must be finite");
  }
  double radius() const { return radius_; }
  template <int D>
  void setup(const SetupContext<D>& ctx) {
    static_assert(D <= 3);
    double rmax = radius_;
    if (radius_ <= 0)
      for (double R : ctx.particles.field(fields::radius)) rmax = std::max(rmax, R);
    cutoff_ = 2.0 * rmax;
  }
  double cutoff() const { return cutoff_; }
  double rupture(double Ri, double Rj) const { return Ri + Rj; }

  template <class P>
  auto bond(const P& p) const {
    return interacts(p);
  }
  template <class P>
  auto interacts(const P& p) const {
    const auto S = p.radius_i + p.radius_j;
    return p.r2 < S * S;
  }
  template <class P>
  void operator()(P& p) const {
    constexpr int D = static_cast<int>(std::tuple_size_v<decltype(p.d)>);
    const auto S = p.radius_i + p.radius_j;
    const auto r = pair::sqrt(p.r2), u = 1.0 / (r * S);  // 1 / r and 1 / S from one division
    const auto inv_r = S * u;
    const auto delta = S - r, sd = pair::sqrt(delta);
    const auto k = (4.0 / 3.0 * E_) * pair::sqrt(p.radius_i * p.radius_j * (r * u));
    auto vn = p.dv[0] * p.d[0];
    for (int a = 1; a < D; ++a) vn = vn + p.dv[a] * p.d[a];
    vn = vn * inv_r;
    const auto fd = gamma_ * sd * vn;  // minus the damping force
    const auto F = k * delta * sd - fd;
    p.force = F * inv_r;
    p.energy = 0.4 * k * delta * delta * sd;  // (8/15) E* sqrt(R_eff) delta^(5/2)
    const auto w = 0.5 * fd * vn;
    p.extra_i[0] = w;
    p.extra_j[0] = w;
    for (int a = 0; a < D; ++a) {
      const auto g = fd * inv_r * p.d[a], f = p.force * p.d[a];
      p.extra_i[1 + a] = g;
      p.extra_j[1 + a] = -g;
      p.extra_i[4 + a] = f;
      p.extra_j[4 + a] = -f;
    }
  }
  bool extras_wanted(bool accepted) const { return accepted && gamma_ > 0; }
  template <int D>
  void accepted(const pair::Accepted<D>& a) const {
    if (!a.extras) return;
    double* diss = a.particles.field("dissipated_energy").data();
    const double dt = a.dt;
    for (std::size_t i = 0; i < a.particles.size(); ++i) {
      const double* x = a.extras + extras * i;
      double fg = 0;
      for (int k = 0; k < D; ++k) fg += x[4 + k] * x[1 + k];
      diss[i] += dt * x[0] + 0.5 * dt * dt * a.particles.inv_mass[i] * fg;
    }
  }

 private:
  double E_, gamma_, radius_, cutoff_ = 0;
};
}  // namespace

MODMD_PAIR_PLUGIN(Hertz, "hertz", "1.0",
                  "Hertz contact F = (4/3) E* sqrt(R_eff) delta^(3/2), optional damping -gamma_n sqrt(delta) v_n; "
                  "no cohesion",
                  {modmd::positive(modmd::param_float("modulus", 1000.0, "energy/length^3",
                                                      "effective modulus E* (1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j)")),
                   modmd::param_float("damping", 0.0, "mass/(time length^(1/2))",
                                      "gamma_n of the Kuwabara-Kono damping F_d = -gamma_n sqrt(delta) v_n (0: elastic)",
                                      0.0),
                   modmd::optional_param(modmd::positive(modmd::param_float(
                       "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))})
