// Nose-Hoover chain thermostat (Martyna, Klein & Tuckerman, J. Chem. Phys. 97, 2635 (1992)), with
// the Trotter factorisation of Martyna, Tuckerman, Tobias & Klein, Mol. Phys. 87, 1117 (1996).
// The usual scheme is NHC(dt/2) VV NHC(dt/2); applied once per step after velocity Verlet, the
// step sequence is cyclically the same with the two half steps merged into one NHC(dt), a
// symmetric sweep over the chain. Masses Q_1 = N_f T tau^2, Q_j = T tau^2 (j > 1).
// The extended energy (conserved):
//   H = K + U + sum_j Q_j v_j^2 / 2 + N_f T xi_1 + T sum_{j>1} xi_j
// is written per particle as `nose_hoover_conserved`.
#include <cmath>
#include <vector>
#include <modmd/plugin.hpp>

#include "../common.hpp"

namespace {
using namespace modmd;

template <int D>
class NoseHoover final : public Thermostat<D> {
 public:
  explicit NoseHoover(const Params& p)
      : T_(p.number("temperature")),
        tau_(p.number("tau")),
        m_(static_cast<std::size_t>(p.integer("chain"))),
        remove_com_(p.boolean("remove_com_dof")),
        xi_(m_, 0.0),
        vxi_(m_, 0.0),
        Q_(m_, 0.0) {}
  Requirements requirements() const override {
    Requirements r;
    r.energy = true;
    return r;
  }
  void setup(const SetupContext<D>& ctx) override {
    nf_ = thermostat::degrees_of_freedom(ctx.particles, remove_com_);
    for (std::size_t j = 0; j < m_; ++j) Q_[j] = (j == 0 ? nf_ : 1.0) * T_ * tau_ * tau_;
  }
  void apply(ThermostatContext<D>& ctx) override {
    double K = thermostat::kinetic_energy(ctx.particles);
    const double w = ctx.dt;
    auto G = [&](std::size_t j) {
      return j == 0 ? (2.0 * K - nf_ * T_) / Q_[0] : (Q_[j - 1] * vxi_[j - 1] * vxi_[j - 1] - T_) / Q_[j];
    };
    auto update = [&](std::size_t j) {  // v_j over w/2, damped by v_{j+1} over w/4 on both sides
      if (j + 1 < m_) vxi_[j] *= std::exp(-0.25 * w * vxi_[j + 1]);
      vxi_[j] += 0.5 * w * G(j);
      if (j + 1 < m_) vxi_[j] *= std::exp(-0.25 * w * vxi_[j + 1]);
    };
    for (std::size_t j = m_; j-- > 0;) update(j);
    const double s = std::exp(-w * vxi_[0]);
    thermostat::scale_velocities(ctx.particles, s);
    K *= s * s;
    for (std::size_t j = 0; j < m_; ++j) xi_[j] += w * vxi_[j];
    for (std::size_t j = 0; j < m_; ++j) update(j);
  }
  void sample_state(const SampleContext<D>& ctx, ObservableSink& out) override {
    const double n = static_cast<double>(ctx.particles.size());
    double h = thermostat::kinetic_energy(ctx.particles) + ctx.potential.energy;
    for (std::size_t j = 0; j < m_; ++j) h += 0.5 * Q_[j] * vxi_[j] * vxi_[j] + (j == 0 ? nf_ : 1.0) * T_ * xi_[j];
    out.scalar("nose_hoover_conserved", h / n, "energy");
    out.scalar("nose_hoover_xi_velocity", vxi_[0], "1/time");
  }

  void save_state(StateArchive& a) const override {
    a.put("xi", xi_);
    a.put("vxi", vxi_);
  }
  void load_state(const StateArchive& a) override {
    if (a.doubles("xi").size() != m_ || a.doubles("vxi").size() != m_)
      throw std::runtime_error("nose-hoover: the checkpoint has another chain length");
    xi_ = a.doubles("xi");
    vxi_ = a.doubles("vxi");
  }

 private:
  double T_, tau_;
  std::size_t m_;
  bool remove_com_;
  std::vector<double> xi_, vxi_, Q_;
  double nf_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "nose-hoover", modmd::Kind::Thermostat, "1.0",
    "Nose-Hoover chain thermostat (Martyna-Klein-Tuckerman 1992), with its conserved extended energy",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "target temperature T", 0.0),
     modmd::positive(modmd::param_float("tau", 0.5, "time", "period of the thermostat oscillation")),
     modmd::param_int("chain", 3, "number of thermostats in the chain (1: plain Nose-Hoover)", 1, 20),
     modmd::param_bool("remove_com_dof", true, "N_f = D (N - 1) (momentum conserved) instead of D N")},
    modmd::factory2<NoseHoover>(), modmd::factory3<NoseHoover>()})
