// Maxwell-Boltzmann velocities at a temperature, with zero total momentum.
#include <cmath>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class MaxwellBoltzmann final : public Initializer<D> {
 public:
  explicit MaxwellBoltzmann(const Params& p) : T_(p.number("temperature")), exact_(p.boolean("exact")) {}
  void apply(InitContext<D>& ctx) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    require_particles(n);
    Vec<D> p{};
    double M = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double m = 1.0 / P.inv_mass[i];
      const double s = std::sqrt(T_ * P.inv_mass[i]);  // sigma_v = sqrt(kT/m)
      for (int k = 0; k < D; ++k) {
        P.v[i][k] = s * ctx.rng.normal();
        p[k] += m * P.v[i][k];
      }
      M += m;
    }
    double twoK = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < D; ++k) P.v[i][k] -= p[k] / M;  // zero total momentum
      twoK += dot<D>(P.v[i], P.v[i]) / P.inv_mass[i];
    }
    if (exact_ && n > 1 && twoK > 0) {  // T = 2K / (D (N - 1)), as LAMMPS' velocity create
      const double scale = std::sqrt(T_ * D * static_cast<double>(n - 1) / twoK);
      for (auto& v : P.v)
        for (int k = 0; k < D; ++k) v[k] *= scale;
    }
  }
  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override {
    require_particles(ctx.particles);
    return 0;
  }

 private:
  static void require_particles(std::size_t n) {
    if (n == 0) throw std::runtime_error("no particles yet: put maxwell-boltzmann after the initializer that creates them");
  }
  double T_;
  bool exact_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "maxwell-boltzmann", modmd::Kind::Initializer, "1.0",
    "Gaussian velocities at a temperature with zero total momentum",
    {modmd::param_float("temperature", std::nullopt, "energy (k_B = 1)", "target temperature", 0.0),
     modmd::param_bool("exact", true,
                       "rescale so that 2K / (D (N-1)) equals the temperature exactly")},
    modmd::factory2<MaxwellBoltzmann>(), modmd::factory3<MaxwellBoltzmann>()})
