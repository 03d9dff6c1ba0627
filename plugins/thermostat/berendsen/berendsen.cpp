// Berendsen weak coupling (Berendsen et al., J. Chem. Phys. 81, 3684 (1984)): velocities are
// scaled once per step by lambda = sqrt(1 + (dt / tau) (T_0 / T - 1)), which relaxes T to T_0
// exponentially with time constant tau. It does not sample the canonical ensemble: the kinetic
// energy fluctuations are suppressed (docs/thermostats.md shows the variance test failing).
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common.hpp"

namespace {
using namespace modmd;

template <int D>
class Berendsen final : public Thermostat<D> {
 public:
  explicit Berendsen(const Params& p)
      : T_(p.number("temperature")), tau_(p.number("tau")), remove_com_(p.boolean("remove_com_dof")) {}
  void setup(const SetupContext<D>& ctx) override { nf_ = thermostat::degrees_of_freedom(ctx.particles, remove_com_); }
  void apply(ThermostatContext<D>& ctx) override {
    const double K = thermostat::kinetic_energy(ctx.particles);
    if (!(K > 0)) return;
    const double T = 2.0 * K / nf_;
    const double l2 = std::max(0.0, 1.0 + ctx.dt / tau_ * (T_ / T - 1.0));
    thermostat::scale_velocities(ctx.particles, std::sqrt(l2));
  }

 private:
  double T_, tau_;
  bool remove_com_;
  double nf_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "berendsen", modmd::Kind::Thermostat, "1.0",
    "Berendsen weak-coupling velocity scaling (not canonical: suppresses kinetic-energy fluctuations)",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "target temperature T_0", 0.0),
     modmd::positive(modmd::param_float("tau", 0.1, "time", "coupling time constant")),
     modmd::param_bool("remove_com_dof", true, "N_f = D (N - 1) (momentum conserved) instead of D N")},
    modmd::factory2<Berendsen>(), modmd::factory3<Berendsen>()})
