// Langevin thermostat as the O step of the OBABO splitting (Bussi & Parrinello, Phys. Rev. E 75,
// 056707 (2007)). Applied once per step after velocity Verlet (B A B), the sequence of steps is
//   ... B A B O(dt) B A B O(dt) ...  =  ... [O(dt/2) B A B O(dt/2)] [O(dt/2) B A B O(dt/2)] ...
// because two consecutive exact O half-steps compose to one O(dt): the trajectory is exactly OBABO
// sampled after its O step. The O step is exact for any friction:
//   v <- c v + sqrt((1 - c^2) T / m) R,   c = exp(-gamma dt),   R ~ N(0, 1) per component.
// BAOAB (Leimkuhler & Matthews 2013) would put the O step between the two drifts, i.e. inside the
// integrator's step; a post-step thermostat cannot do that (docs/thermostats.md).
// The accumulated heat gives `langevin_conserved` = (K + U + energy given to the bath) / N.
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common.hpp"

namespace {
using namespace modmd;

template <int D>
class Langevin final : public Thermostat<D> {
 public:
  explicit Langevin(const Params& p) : T_(p.number("temperature")), gamma_(p.number("friction")) {}
  Requirements requirements() const override {
    Requirements r;
    r.energy = true;
    return r;
  }
  void setup(const SetupContext<D>& ctx) override { rng_ = &ctx.rng; }
  void apply(ThermostatContext<D>& ctx) override {
    auto& P = ctx.particles;
    const double c = std::exp(-gamma_ * ctx.dt);
    const double s = std::sqrt((1.0 - c * c) * T_);
    double dK = 0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double m = 1.0 / P.inv_mass[i];
      const double sig = s * std::sqrt(P.inv_mass[i]);
      auto& v = P.v[i];
      const double before = dot<D>(v, v);
      for (int k = 0; k < D; ++k) v[k] = c * v[k] + sig * rng_->normal();
      dK += 0.5 * m * (dot<D>(v, v) - before);
    }
    reservoir_ -= dK;
  }
  void sample_state(const SampleContext<D>& ctx, ObservableSink& out) override {
    const double n = static_cast<double>(ctx.particles.size());
    out.scalar("langevin_conserved", (thermostat::kinetic_energy(ctx.particles) + ctx.potential.energy + reservoir_) / n,
               "energy");
  }

  void save_state(StateArchive& a) const override { a.put_number("reservoir", reservoir_); }
  void load_state(const StateArchive& a) override { reservoir_ = a.number("reservoir"); }

 private:
  double T_, gamma_, reservoir_ = 0;
  Rng* rng_ = nullptr;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "langevin", modmd::Kind::Thermostat, "1.0",
    "Langevin dynamics: exact Ornstein-Uhlenbeck velocity step after velocity Verlet (OBABO splitting)",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "bath temperature T", 0.0),
     modmd::positive(modmd::param_float("friction", 1.0, "1/time", "friction coefficient gamma"))},
    modmd::factory2<Langevin>(), modmd::factory3<Langevin>()})
