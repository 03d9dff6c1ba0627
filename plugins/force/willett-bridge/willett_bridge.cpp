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
#include <modmd/plugin.hpp>
#include <numbers>

#include "../common/pair_bonds.hpp"

namespace {
using namespace modmd;

constexpr double kA = 2.1, kB = 10.0;

struct Law {
  double gcos, V, sc, kn;  // gamma cos(theta), volume, rupture gap, (4/3) E*
  double w = std::sqrt(4.0 * kB - kA * kA), at0 = std::atan(kA / std::sqrt(4.0 * kB - kA * kA));
  // Per pair: R (Derjaguin), contact force A = 2 pi R gamma cos(theta), q = sqrt(R / V) / 2,
  // core stiffness kc = (4/3) E* sqrt(R_eff).
  struct Pair {
    double A, q, kc;
  };
  Pair pair(double Ri, double Rj) const {
    const double Rd = 2.0 * Ri * Rj / (Ri + Rj);
    return {2.0 * std::numbers::pi * Rd * gcos, 0.5 * std::sqrt(Rd / V), kn * std::sqrt(0.5 * Rd)};
  }
  // radial force, positive = repulsive; bridged = capillary part included
  static double force(const Pair& p, double s, bool bridged) {
    if (s <= 0) {
      const double delta = -s;
      return p.kc * delta * std::sqrt(delta) - (bridged ? p.A : 0.0);
    }
    if (!bridged) return 0.0;
    const double x = p.q * s;
    return -p.A / (1.0 + x * (kA + kB * x));
  }
  double ubridge(const Pair& p, double s) const {  // stored capillary energy, zero at contact
    if (s <= 0) return p.A * s;
    const double x = p.q * s;
    return p.A / p.q * (2.0 / w) * (std::atan((2.0 * kB * x + kA) / w) - at0);
  }
  static double ucore(const Pair& p, double s) {
    if (s >= 0) return 0.0;
    const double delta = -s;
    return 0.4 * p.kc * delta * delta * std::sqrt(delta);
  }
};

template <int D>
class WillettBridge final : public Force<D> {
 public:
  explicit WillettBridge(const Params& p) : radius_(p.has("radius") ? p.number("radius") : 0.0) {
    const double theta = p.number("contact_angle");
    law_.gcos = p.number("surface_tension") * std::cos(theta);
    law_.V = p.number("volume");
    law_.sc = (1.0 + 0.5 * theta) * std::cbrt(law_.V);
    law_.kn = 4.0 / 3.0 * p.number("modulus");
    if (!(std::cos(theta) > 0)) throw ParamError("contact_angle", "must be below pi/2 (radians) for an attractive bridge");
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
    cutoff_ = 2.0 * rmax + law_.sc;
    dt_ = ctx.dt;
  }
  double cutoff() const override { return cutoff_; }
  bool has_history() const override { return true; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    bonds_.sync(*ctx.pairs, ctx.particles);
    list_ = ctx.pairs;
    if (req.energy || req.virial || req.per_particle_energy) return pairs<true>(ctx, req, out);
    pairs<false>(ctx, req, out);
  }

  void accept(const ForceContext<D>& ctx) override {
    bonds_.sync(*ctx.pairs, ctx.particles);
    list_ = ctx.pairs;
    commit(ctx);
  }

  void bonds(const Particles<D>& P, std::vector<typename Force<D>::Bond>& out) const override {
    out.clear();
    if (!list_) return;
    const auto& on = bonds_.on();
    const PairList& L = *list_;
    if (on.size() != L.pairs()) return;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
        if (on[k]) out.push_back({static_cast<std::uint32_t>(i), L.j[k], R(P, i) + R(P, L.j[k]) + law_.sc});
  }

  void save_state(StateArchive& a) const override { bonds_.save(a); }
  void load_state(const StateArchive& a) override { bonds_.load(a); }

 private:
  double R(const Particles<D>& P, std::size_t i) const { return radius_ > 0 ? radius_ : P.field(fields::radius)[i]; }

  template <bool EV>
  void pairs(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const Box<D>& box = ctx.box;
    const std::uint8_t* on = bonds_.on().data();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    bonds::EnergyTally tally;
    tally.pe = EV && req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    tally.be = EV && req.energy ? P.field("bridge_energy").data() : nullptr;
    if (tally.be) std::fill(tally.be, tally.be + P.size(), 0.0);
    const Law law = law_;
    const double sc = law.sc, R0 = radius_;
    const typename Law::Pair p0 = law.pair(R0 > 0 ? R0 : 1.0, R0 > 0 ? R0 : 1.0);
    const Vec<D>* x = P.x.data();
    Vec<D>* f = P.f.data();
    for (std::size_t i = 0; i < P.size(); ++i) {
      const std::uint32_t k0 = L.offset[i], k1 = L.offset[i + 1], kimg = L.image[i];
      const Vec<D> xi = x[i];
      const double Ri = rad ? rad[i] : R0;
      Vec<D> fi{};
      for (std::uint32_t k = k0; k < k1; ++k) {
        const std::uint32_t j = L.j[k];
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = xi[a] - x[j][a];
        if (k >= kimg) box.minimum_image(d);
        const double r2 = dot<D>(d, d);
        const double S = Ri + (rad ? rad[j] : R0);
        const bool b = on[k] != 0;
        if (b ? r2 > (S + sc) * (S + sc) : r2 >= S * S) continue;  // nothing / ruptures at the next accept
        const double r = std::sqrt(r2), s = r - S;
        const typename Law::Pair p = rad ? law.pair(Ri, rad[j]) : p0;
        const double F = Law::force(p, s, b);
        const double q = F / r;
        for (int a = 0; a < D; ++a) {
          fi[a] += q * d[a];
          f[j][a] -= q * d[a];
        }
        if constexpr (EV) {
          const double u = (b ? law.ubridge(p, s) : 0.0) + Law::ucore(p, s);
          tally.add(i, j, u, F * r);
        }
      }
      for (int a = 0; a < D; ++a) f[i][a] += fi[a];
    }
    if constexpr (EV) tally.into(out);
  }

  // The stored capillary energy a rupture removes: U_b at the middle of the step that crossed
  // s_c (from the separation speed), the formula continued past s_c (see capillary-bridge).
  double urupture(const Particles<D>& P, std::size_t i, std::size_t j, const Vec<D>& d, double r, double S,
                  const typename Law::Pair& p) const {
    double rdot = 0;
    for (int a = 0; a < D; ++a) rdot += (P.v[i][a] - P.v[j][a]) * d[a];
    rdot /= r;
    return law_.ubridge(p, r - 0.5 * rdot * dt_ - S);
  }

  void commit(const ForceContext<D>& ctx) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    auto& on = bonds_.on();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    double* diss = P.field("dissipated_energy").data();
    double* count = P.field("bridges").data();
    auto Rof = [&](std::size_t i) { return rad ? rad[i] : radius_; };
    auto diff = [&](std::size_t i, std::size_t j, bool img) {
      Vec<D> d;
      for (int a = 0; a < D; ++a) d[a] = P.x[i][a] - P.x[j][a];
      if (img) ctx.box.minimum_image(d);
      return d;
    };
    if (!bonds_.lost().empty()) {  // fell out of a rebuilt list: beyond the list radius, ruptured
      for (const auto& l : bonds_.lost()) {
        const std::uint32_t i = l.i, j = l.j;
        const Vec<D> d = diff(i, j, true);
        const double u = urupture(P, i, j, d, std::sqrt(dot<D>(d, d)), Rof(i) + Rof(j), law_.pair(Rof(i), Rof(j)));
        diss[i] += 0.5 * u;
        diss[j] += 0.5 * u;
      }
      bonds_.lost().clear();
    }
    std::fill(count, count + P.size(), 0.0);
    const double sc = law_.sc;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double Ri = Rof(i);
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k) {
        const std::uint32_t j = L.j[k];
        const double S = Ri + Rof(j);
        const Vec<D> d = diff(i, j, k >= L.image[i]);
        const double r = std::sqrt(dot<D>(d, d)), s = r - S;
        if (on[k]) {
          if (s > sc) {
            const double u = urupture(P, i, j, d, r, S, law_.pair(Ri, Rof(j)));
            diss[i] += 0.5 * u;
            diss[j] += 0.5 * u;
            on[k] = 0;
            continue;
          }
        } else {
          if (s > 0) continue;
          on[k] = 1;  // contact: the bridge forms at U_b(s) = A s <= 0
          const double u = law_.ubridge(law_.pair(Ri, Rof(j)), s);
          diss[i] -= 0.5 * u;
          diss[j] -= 0.5 * u;
        }
        count[i] += 1.0;
        count[j] += 1.0;
      }
    }
  }

  double radius_;
  Law law_{};
  double cutoff_ = 0, dt_ = 0;
  bonds::PairBonds<D> bonds_;
  const PairList* list_ = nullptr;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "willett-bridge", modmd::Kind::Force, "1.0",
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
         "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))},
    modmd::factory2<WillettBridge>(), modmd::factory3<WillettBridge>()})
