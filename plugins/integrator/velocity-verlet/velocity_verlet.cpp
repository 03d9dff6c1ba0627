// Velocity Verlet (Swope et al. 1982; README.md): x += v dt + f dt^2 / 2m; v += (f(t) + f(t+dt)) dt / 2m.
// Second order, symplectic, time reversible, one force evaluation per step. Rotating grains
// (modmd/rotation.hpp) get the same half kicks of omega with torque / I. The loops split
// over the run's threads (element-wise: the result does not depend on the count).
#include <modmd/parallel.hpp>
#include <modmd/plugin.hpp>
#include <modmd/rotation.hpp>

namespace {
using namespace modmd;

template <int D>
class VelocityVerlet final : public Integrator<D> {
 public:
  explicit VelocityVerlet(const Params& p) : dt_(p.number("dt")) {}
  double dt() const override { return dt_; }

  void step(StepContext<D>& ctx) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    const double h = 0.5 * dt_;
    Vec<D>* x = P.x.data();
    Vec<D>* v = P.v.data();
    const Vec<D>* f = P.f.data();
    const double* im = P.inv_mass.data();
    const bool rotating = rotation::present(P);
    if (rotating) rotation::kick(P, h);
    parallel_for(n, [&](std::size_t i) {
      for (int k = 0; k < D; ++k) {
        v[i][k] += h * im[i] * f[i][k];  // half kick
        x[i][k] += dt_ * v[i][k];        // drift
      }
    });
    ctx.forces.evaluate(Stage::Final);
    f = P.f.data();
    parallel_for(n, [&](std::size_t i) {
      for (int k = 0; k < D; ++k) v[i][k] += h * im[i] * f[i][k];  // second half kick
    });
    if (rotating) rotation::kick(P, h);
  }

 private:
  double dt_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "velocity-verlet", modmd::Kind::Integrator, "1.0",
    "velocity Verlet: second order, symplectic, one force evaluation per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<VelocityVerlet>(), modmd::factory3<VelocityVerlet>()})
