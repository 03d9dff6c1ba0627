// Explicit (forward) Euler: x(t + dt) = x + v dt; v(t + dt) = v + f(x) dt / m, both from the
// state at t. First order, not symplectic: on a harmonic oscillator the energy grows by the
// factor (1 + omega^2 dt^2) every step, for any dt. One force evaluation per step. For
// comparisons and teaching, not for production runs.
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class Euler final : public Integrator<D> {
 public:
  explicit Euler(const Params& p) : dt_(p.number("dt")) {}
  double dt() const override { return dt_; }

  void step(StepContext<D>& ctx) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    const double h = dt_;
    Vec<D>* x = P.x.data();
    Vec<D>* v = P.v.data();
    const Vec<D>* f = P.f.data();
    const double* im = P.inv_mass.data();
    for (std::size_t i = 0; i < n; ++i) {
      const double c = h * im[i];
      for (int k = 0; k < D; ++k) {
        x[i][k] += h * v[i][k];  // with the old velocity
        v[i][k] += c * f[i][k];  // with the old force
      }
    }
    ctx.forces.evaluate(Stage::Final);
  }

 private:
  double dt_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "euler", modmd::Kind::Integrator, "1.0",
    "explicit Euler: first order, energy grows every step (reference/teaching only), one force evaluation per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<Euler>(), modmd::factory3<Euler>()})
