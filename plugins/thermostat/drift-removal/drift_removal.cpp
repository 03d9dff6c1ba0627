// Drift removal (thesis ch. 3.2.4; docs/granular-observables.md): every `every` steps the mass-weighted mean
// velocity V = sum_i m_i v_i / sum_i m_i (total momentum / total mass) is subtracted from every
// particle, on all axes or on the listed `axes` only. Relative velocities are unchanged; the
// kinetic energy drops by M |V|^2 / 2, which is accumulated as `drift_energy_removed` (per
// particle) for the energy bookkeeping of driven runs.
#include <array>
#include <cmath>
#include <modmd/plugin.hpp>
#include <string>

namespace {
using namespace modmd;

template <int D>
class DriftRemoval final : public Thermostat<D> {
 public:
  explicit DriftRemoval(const Params& p) : every_(static_cast<std::uint64_t>(p.integer("every"))) {
    if (!p.has("axes")) {
      mask_.fill(true);
      return;
    }
    mask_.fill(false);
    const auto& axes = p.strings("axes");
    if (axes.empty()) throw ParamError("axes", "give at least one axis (absent: all axes)");
    for (const std::string& a : axes) {
      if (a.size() != 1 || a[0] < 'x' || a[0] >= 'x' + D)
        throw ParamError("axes", "'" + a + "' is not an axis of a " + std::to_string(D) + "D scene");
      const int k = a[0] - 'x';
      if (mask_[k]) throw ParamError("axes", "axis '" + a + "' is listed twice");
      mask_[k] = true;
    }
  }
  void apply(ThermostatContext<D>& ctx) override {
    if (ctx.step % every_ != 0) return;
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (n == 0) return;
    Vec<D> mom{};
    double M = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double m = 1.0 / P.inv_mass[i];
      for (int k = 0; k < D; ++k) mom[k] += m * P.v[i][k];
      M += m;
    }
    Vec<D> V{};
    double v2 = 0;
    for (int k = 0; k < D; ++k)
      if (mask_[k]) {
        V[k] = mom[k] / M;
        v2 += V[k] * V[k];
      }
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) P.v[i][k] -= V[k];
    last_speed_ = std::sqrt(v2);
    removed_ += 0.5 * M * v2 / static_cast<double>(n);
  }
  void sample(ObservableSink& out) override {
    out.scalar("drift_speed", last_speed_, "length/time");
    out.scalar("drift_energy_removed", removed_, "energy");
  }
  void save_state(StateArchive& a) const override {
    a.put_number("energy_removed", removed_);
    a.put_number("last_speed", last_speed_);
  }
  void load_state(const StateArchive& a) override {
    removed_ = a.number("energy_removed");
    last_speed_ = a.number("last_speed");
  }

 private:
  std::uint64_t every_;
  std::array<bool, D> mask_{};
  double removed_ = 0, last_speed_ = 0;
};

ParamSpec axes_param() {
  ParamSpec s;
  s.name = "axes";
  s.type = ParamType::StringArray;
  s.doc = "axes on which the mean velocity is removed, e.g. [\"z\"] (default: all)";
  s.optional = true;
  return s;
}
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "drift-removal", modmd::Kind::Thermostat, "1.0",
    "subtracts the mass-weighted mean velocity (total momentum / total mass) every N steps",
    {modmd::param_int("every", 1, "apply on steps divisible by this", 1),
     axes_param()},
    modmd::factory2<DriftRemoval>(), modmd::factory3<DriftRemoval>()})
