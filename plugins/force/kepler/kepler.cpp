// Kepler central force: every particle is a test mass m in the field of a fixed point mass at
// `center`: F = -gm m (x - c) / r^3, U = -gm m / r (gm = G M; for m = 1 the energy is -gm / r).
// The exactly solvable orbit (Kepler's equation) makes it the second reference force for
// integrator tests, beside harmonic-trap.
#include <modmd/plugin.hpp>

#include "../common/center.hpp"

#include <cmath>

namespace {
using namespace modmd;

template <int D>
class Kepler final : public Force<D> {
 public:
  explicit Kepler(const Params& p) : gm_(p.number("gm")), center_(p) {}
  void setup(const SetupContext<D>& ctx) override { center_.setup(ctx.box); }
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    const Vec<D>* x = P.x.data();
    Vec<D>* f = P.f.data();
    const double* im = P.inv_mass.data();
    double* pe = req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    const double gm = gm_;
    double e = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (im[i] == 0.0) continue;  // an immobile particle (infinite mass) feels no field here
      const Vec<D> d = ctx.box.displacement_exact(x[i], center_.point());  // nearest image of the centre
      const double r2 = dot<D>(d, d);
      const double r = std::sqrt(r2);
      const double gmm = gm / im[i];
      const double s = gmm / (r2 * r);
      for (int a = 0; a < D; ++a) f[i][a] -= s * d[a];
      const double u = -gmm / r;
      e += u;
      if (pe) pe[i] += u;
    }
    if (req.energy) out.energy += e;
  }

 private:
  double gm_;
  forces::Center<D> center_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "kepler", modmd::Kind::Force, "1.0", "Kepler central force F = -gm m (x - c) / |x - c|^3, U = -gm m / r",
    {modmd::param_float("gm", 1.0, "length^3/time^2", "gravitational parameter G M of the central mass", 0.0),
     modmd::optional_param(
         modmd::param_floats("center", std::nullopt, "length", "position of the central mass (default: the box centre)",
                             -1))},
    modmd::factory2<Kepler>(), modmd::factory3<Kepler>()})
