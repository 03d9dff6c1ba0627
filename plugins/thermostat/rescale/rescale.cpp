// The thesis' velocity rescaling (thesis ch. 5; README.md): measure the temperature averaged over a
// window of `window` steps; if it differs from the target by more than `tolerance` (relative),
// scale all velocities by sqrt(T_set / T_measured) and measure again; once a window's mean is
// within the tolerance, stop: the rest of the run is plain NVE. It is an equilibration device,
// not a thermostat for sampling: the production part is microcanonical (docs/thermostats.md).
// Writes `rescale_active` (1 while still rescaling, 0 once stopped) and `rescale_count`.
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common.hpp"

namespace {
using namespace modmd;

template <int D>
class Rescale final : public Thermostat<D> {
 public:
  explicit Rescale(const Params& p)
      : T_(p.number("temperature")),
        tol_(p.number("tolerance")),
        window_(static_cast<std::uint64_t>(p.integer("window"))),
        keep_(p.boolean("keep_going")),
        remove_com_(p.boolean("remove_com_dof")) {}
  void setup(const SetupContext<D>& ctx) override { nf_ = thermostat::degrees_of_freedom(ctx.particles, remove_com_); }
  void apply(ThermostatContext<D>& ctx) override {
    if (done_) return;
    sum_ += 2.0 * thermostat::kinetic_energy(ctx.particles) / nf_;
    if (++count_ < window_) return;
    const double Tm = sum_ / static_cast<double>(count_);
    sum_ = 0;
    count_ = 0;
    if (std::abs(Tm - T_) <= tol_ * T_ && !keep_) {
      done_ = true;
      return;
    }
    if (Tm > 0) {
      thermostat::scale_velocities(ctx.particles, std::sqrt(T_ / Tm));
      ++rescales_;
    }
  }
  void sample(ObservableSink& out) override {
    out.scalar("rescale_active", done_ ? 0.0 : 1.0);
    out.scalar("rescale_count", static_cast<double>(rescales_));
  }

 private:
  double T_, tol_;
  std::uint64_t window_;
  bool keep_, remove_com_;
  double nf_ = 0, sum_ = 0;
  std::uint64_t count_ = 0, rescales_ = 0;
  bool done_ = false;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "rescale", modmd::Kind::Thermostat, "1.0",
    "the thesis' windowed velocity rescaling to a set temperature, stopping once within a tolerance",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "set temperature T_set", 0.0),
     modmd::positive(modmd::param_float("tolerance", 0.01, "", "stop once |<T>_window - T_set| <= tolerance T_set")),
     modmd::param_int("window", 100, "steps over which T is averaged before each decision", 1),
     modmd::param_bool("keep_going", false, "never stop: rescale after every window (for tests and comparisons)"),
     modmd::param_bool("remove_com_dof", true, "N_f = D (N - 1) (momentum conserved) instead of D N")},
    modmd::factory2<Rescale>(), modmd::factory3<Rescale>()})
