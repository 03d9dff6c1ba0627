// Hertz contact between elastic spheres (Hertz 1882; Johnson, Contact Mechanics, 1985, ch. 4), with
// optional viscoelastic damping of the Kuwabara-Kono form (Kuwabara & Kono 1987; Brilliantov,
// Spahn, Hertzsch & Poeschel 1996, Phys. Rev. E 53, 5382). For radii R_i, R_j at distance r:
//   overlap delta = R_i + R_j - r (contact while delta > 0), R_eff = R_i R_j / (R_i + R_j),
//   F_el = (4/3) E* sqrt(R_eff) delta^(3/2),  U_el = (8/15) E* sqrt(R_eff) delta^(5/2),
//   F_d  = -gamma_n sqrt(delta) v_n,          v_n = (v_i - v_j) . (x_i - x_j) / r,
// radial force F_el + F_d (positive = repulsive), no cohesion, no tangential force.
// Contact state per pair of ids beside the neighbour list (PairBonds): a contact begins at the
// first accepted step with delta > 0 and ends at the first with delta <= 0. It is what the
// `bridges` analyzer counts (fields "bridges", "bridge_energy" = U_el, "dissipated_energy"); the
// force itself is a function of the state (also at trial stages). The energy the damping removes
// is booked per particle in accept(): dt * gamma_n sqrt(delta) v_n(t+dt/2) v_n(t+dt), the work of
// the force computed at the accepted state over the two half kicks of a kick-drift-kick
// integrator (v(t+dt) estimated from this force's own pair forces), so that
// K + U_el + dissipated is conserved up to integration error.
#include <algorithm>
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common/pair_bonds.hpp"

namespace {
using namespace modmd;

template <int D>
class Hertz final : public Force<D> {
 public:
  explicit Hertz(const Params& p)
      : E_(p.number("modulus")), gamma_(p.number("damping")), radius_(p.has("radius") ? p.number("radius") : 0.0) {
    if (!std::isfinite(E_)) throw ParamError("modulus", "must be finite");
    if (!std::isfinite(gamma_)) throw ParamError("damping", "must be finite");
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
    cutoff_ = 2.0 * rmax;
    dt_ = ctx.dt;
  }
  double cutoff() const override { return cutoff_; }
  bool has_history() const override { return true; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    list_ = ctx.pairs;
    const bool ev = req.energy || req.virial || req.per_particle_energy;
    const bool damp = gamma_ > 0;
    if (ev) return damp ? pairs<true, true>(ctx, req, out) : pairs<true, false>(ctx, req, out);
    damp ? pairs<false, true>(ctx, req, out) : pairs<false, false>(ctx, req, out);
  }

  void accept(const ForceContext<D>& ctx) override {
    bonds_.sync(*ctx.pairs, ctx.particles);
    bonds_.lost().clear();  // a contact cannot leave the list (list radius > contact distance)
    list_ = ctx.pairs;
    if (gamma_ > 0) return commit<true>(ctx);
    commit<false>(ctx);
  }

  void bonds(const Particles<D>& P, std::vector<typename Force<D>::Bond>& out) const override {
    out.clear();
    if (!list_) return;
    const auto& on = bonds_.on();
    const PairList& L = *list_;
    if (on.size() != L.pairs()) return;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
        if (on[k]) out.push_back({static_cast<std::uint32_t>(i), L.j[k], R(P, i) + R(P, L.j[k])});
  }

  void save_state(StateArchive& a) const override { bonds_.save(a); }
  void load_state(const StateArchive& a) override { bonds_.load(a); }

 private:
  double R(const Particles<D>& P, std::size_t i) const { return radius_ > 0 ? radius_ : P.field(fields::radius)[i]; }

  template <bool EV, bool DAMP>
  void pairs(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const Box<D>& box = ctx.box;
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    bonds::EnergyTally tally;
    tally.pe = EV && req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    tally.be = EV && req.energy ? P.field("bridge_energy").data() : nullptr;
    if (tally.be) std::fill(tally.be, tally.be + P.size(), 0.0);
    const double kn = 4.0 / 3.0 * E_, gamma = gamma_, R0 = radius_;
    const Vec<D>* x = P.x.data();
    const Vec<D>* v = P.v.data();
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
        const double Rj = rad ? rad[j] : R0;
        const double S = Ri + Rj;
        if (r2 >= S * S) continue;
        const double r = std::sqrt(r2);
        const double delta = S - r, sd = std::sqrt(delta);
        const double k_ = kn * std::sqrt(Ri * Rj / S);
        double F = k_ * delta * sd;
        if constexpr (DAMP) {
          double vn = 0;
          for (int a = 0; a < D; ++a) vn += (v[i][a] - v[j][a]) * d[a];
          F -= gamma * sd * vn / r;
        }
        const double s = F / r;
        for (int a = 0; a < D; ++a) {
          fi[a] += s * d[a];
          f[j][a] -= s * d[a];
        }
        if constexpr (EV) {
          const double u = 0.4 * k_ * delta * delta * sd;  // (8/15) E* sqrt(R_eff) delta^(5/2)
          tally.add(i, j, u, F * r);
        }
      }
      for (int a = 0; a < D; ++a) f[i][a] += fi[a];
    }
    if constexpr (EV) tally.into(out);
  }

  // Contact flags and counts at the accepted state; with damping, the energy it dissipates.
  template <bool DAMP>
  void commit(const ForceContext<D>& ctx) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    auto& on = bonds_.on();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    double* count = P.field("bridges").data();
    std::fill(count, count + P.size(), 0.0);
    const double kn = 4.0 / 3.0 * E_, gamma = gamma_, R0 = radius_;
    if constexpr (DAMP) {
      acc_.assign(P.size(), Vec<D>{});
      contacts_.clear();
    }
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double Ri = rad ? rad[i] : R0;
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k) {
        const std::uint32_t j = L.j[k];
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = P.x[i][a] - P.x[j][a];
        if (k >= L.image[i]) ctx.box.minimum_image(d);
        const double r2 = dot<D>(d, d);
        const double Rj = rad ? rad[j] : R0;
        const double S = Ri + Rj;
        if (r2 >= S * S) {
          on[k] = 0;
          continue;
        }
        on[k] = 1;
        count[i] += 1.0;
        count[j] += 1.0;
        if constexpr (DAMP) {
          const double r = std::sqrt(r2);
          const double delta = S - r, sd = std::sqrt(delta);
          double vn = 0;
          for (int a = 0; a < D; ++a) vn += (P.v[i][a] - P.v[j][a]) * d[a];
          vn /= r;
          const double F = kn * std::sqrt(Ri * Rj / S) * delta * sd - gamma * sd * vn;
          for (int a = 0; a < D; ++a) {
            acc_[i][a] += F * d[a] / r;
            acc_[j][a] -= F * d[a] / r;
          }
          Vec<D> n;
          for (int a = 0; a < D; ++a) n[a] = d[a] / r;
          contacts_.push_back({static_cast<std::uint32_t>(i), j, gamma * sd * vn, n});
        }
      }
    }
    if constexpr (DAMP) {
      // work of the damping force over the two half kicks around this state: dt F_d . v(t + dt)
      double* diss = P.field("dissipated_energy").data();
      for (const auto& c : contacts_) {
        double vn1 = 0;
        for (int a = 0; a < D; ++a)
          vn1 += (P.v[c.i][a] + 0.5 * dt_ * acc_[c.i][a] * P.inv_mass[c.i] - P.v[c.j][a] -
                  0.5 * dt_ * acc_[c.j][a] * P.inv_mass[c.j]) *
                 c.n[a];
        const double w = dt_ * c.fd * vn1;  // = -dt F_d v_n(t + dt) >= 0 to O(dt)
        diss[c.i] += 0.5 * w;
        diss[c.j] += 0.5 * w;
      }
    }
  }

  struct Contact {
    std::uint32_t i, j;
    double fd;  // gamma sqrt(delta) v_n (minus the radial damping force)
    Vec<D> n;
  };

  double E_, gamma_, radius_;
  double cutoff_ = 0, dt_ = 0;
  bonds::PairBonds<D> bonds_;
  const PairList* list_ = nullptr;
  std::vector<Vec<D>> acc_;
  std::vector<Contact> contacts_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "hertz", modmd::Kind::Force, "1.0",
    "Hertz contact F = (4/3) E* sqrt(R_eff) delta^(3/2), optional damping -gamma_n sqrt(delta) v_n; no cohesion",
    {modmd::positive(modmd::param_float("modulus", 1000.0, "energy/length^3",
                                        "effective modulus E* (1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j)")),
     modmd::param_float("damping", 0.0, "mass/(time length^(1/2))",
                        "gamma_n of the Kuwabara-Kono damping F_d = -gamma_n sqrt(delta) v_n (0: elastic)", 0.0),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))},
    modmd::factory2<Hertz>(), modmd::factory3<Hertz>()})
