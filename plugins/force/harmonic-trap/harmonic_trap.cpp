// External harmonic trap F = -k (x - center), U = k |x - center|^2 / 2: the exactly solvable
// force for integrator tests (omega = sqrt(k / m)).
#include <modmd/plugin.hpp>

#include "../common/center.hpp"

namespace {
using namespace modmd;

template <int D>
class HarmonicTrap final : public Force<D> {
 public:
  explicit HarmonicTrap(const Params& p) : k_(p.number("k")), center_(p) {}
  void setup(const SetupContext<D>& ctx) override { center_.setup(ctx.box); }
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    auto& P = ctx.particles;
    double e = 0;
    double* pe = req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    for (std::size_t i = 0; i < P.size(); ++i) {
      const Vec<D> d = ctx.box.displacement_exact(P.x[i], center_.point());  // nearest image of the centre
      for (int a = 0; a < D; ++a) P.f[i][a] -= k_ * d[a];
      const double u = 0.5 * k_ * dot<D>(d, d);
      e += u;
      if (pe) pe[i] += u;
    }
    if (req.energy) out.energy += e;
  }

 private:
  double k_;
  forces::Center<D> center_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "harmonic-trap", modmd::Kind::Force, "1.0", "external harmonic trap F = -k (x - center)",
    {modmd::param_float("k", 1.0, "energy/length^2", "spring constant", 0.0),
     modmd::optional_param(
         modmd::param_floats("center", std::nullopt, "length", "trap centre (default: the box centre)", -1))},
    modmd::factory2<HarmonicTrap>(), modmd::factory3<HarmonicTrap>()})
