// Stochastic velocity rescaling (Bussi, Donadio & Parrinello, J. Chem. Phys. 126, 014101 (2007)):
// once per step the kinetic energy K is replaced by a draw from the exact solution of
//   dK = (K_0 - K) dt / tau + 2 sqrt(K K_0 / N_f) dW / sqrt(tau),   K_0 = N_f T / 2,
// and all velocities are scaled by sqrt(K_new / K). The canonical distribution of K is stationary.
// The energy handed to the bath is accumulated; H_eff = K + U + (energy given to the bath) is
// conserved up to the integration error (their Eq. 9) and is written as `csvr_conserved` (per
// particle), next to `csvr_reservoir` (the accumulated bath energy, per particle).
#include <cmath>
#include <random>
#include <modmd/plugin.hpp>

#include "../common.hpp"

namespace {
using namespace modmd;

template <int D>
class Csvr final : public Thermostat<D> {
 public:
  explicit Csvr(const Params& p)
      : T_(p.number("temperature")), tau_(p.number("tau")), remove_com_(p.boolean("remove_com_dof")) {}
  Requirements requirements() const override {
    Requirements r;
    r.energy = true;  // for the conserved quantity on sample steps
    return r;
  }
  void setup(const SetupContext<D>& ctx) override {
    rng_ = &ctx.rng;
    nf_ = thermostat::degrees_of_freedom(ctx.particles, remove_com_);
  }
  void apply(ThermostatContext<D>& ctx) override {
    auto& P = ctx.particles;
    const double K = thermostat::kinetic_energy(P);
    if (!(K > 0)) return;
    const double K0 = 0.5 * nf_ * T_;
    const double c = std::exp(-ctx.dt / tau_);
    const double r1 = rng_->normal();
    // sum of N_f - 1 squared standard normals = 2 Gamma((N_f - 1) / 2)
    const double rest = nf_ > 1 ? 2.0 * std::gamma_distribution<double>(0.5 * (nf_ - 1.0), 1.0)(*rng_) : 0.0;
    double Knew = K + (1.0 - c) * (K0 * (rest + r1 * r1) / nf_ - K) + 2.0 * r1 * std::sqrt(K * K0 / nf_ * (1.0 - c) * c);
    if (Knew < 0) Knew = 0;
    thermostat::scale_velocities(P, std::sqrt(Knew / K));
    reservoir_ += K - Knew;
  }
  void sample_state(const SampleContext<D>& ctx, ObservableSink& out) override {
    const double n = static_cast<double>(ctx.particles.size());
    const double K = thermostat::kinetic_energy(ctx.particles);
    out.scalar("csvr_reservoir", reservoir_ / n, "energy");
    out.scalar("csvr_conserved", (K + ctx.potential.energy + reservoir_) / n, "energy");
  }

  void save_state(StateArchive& a) const override { a.put_number("reservoir", reservoir_); }
  void load_state(const StateArchive& a) override { reservoir_ = a.number("reservoir"); }

 private:
  double T_, tau_;
  bool remove_com_;
  double nf_ = 0, reservoir_ = 0;
  Rng* rng_ = nullptr;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "csvr", modmd::Kind::Thermostat, "1.0",
    "stochastic velocity rescaling (Bussi, Donadio, Parrinello 2007): canonical, with a conserved effective energy",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "target temperature T", 0.0),
     modmd::positive(modmd::param_float("tau", 0.1, "time", "relaxation time of the kinetic energy")),
     modmd::param_bool("remove_com_dof", true, "N_f = D (N - 1) (momentum conserved) instead of D N")},
    modmd::factory2<Csvr>(), modmd::factory3<Csvr>()})
