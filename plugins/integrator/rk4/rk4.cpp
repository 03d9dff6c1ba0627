// Classical fourth-order Runge-Kutta on the first-order system y = (x, v), y' = (v, f(x)/m)
// (README.md; Press et al., Numerical Recipes, sec. 17.1):
//   k1 = (v0, a(x0))                          forces on entry (the previous final evaluation)
//   k2 = (v0 + dt/2 a1, a(x0 + dt/2 v0))      trial evaluation
//   k3 = (v0 + dt/2 a2, a(x0 + dt/2 v1))      trial evaluation
//   k4 = (v0 + dt a3,   a(x0 + dt v2))        trial evaluation
//   y(t + dt) = y0 + dt/6 (k1 + 2 k2 + 2 k3 + k4), then the final evaluation at the new state,
// which is the next step's k1. Four force evaluations per step; fourth order, not symplectic.
//
// Positions may be wrapped into the box inside any evaluation (before a neighbour-list build), so
// the stage positions are reached by adding displacement increments to the current x, never by
// assigning x0 + d: a wrap shifts x by a box length and the increments keep that shift. The
// particle velocities are set to the stage velocity at every evaluation (for velocity-dependent
// forces). Stage buffers are allocated on the first step and when the particle count changes.
#include <modmd/plugin.hpp>

#include <vector>

namespace {
using namespace modmd;

template <int D>
class RK4 final : public Integrator<D> {
 public:
  explicit RK4(const Params& p) : dt_(p.number("dt")) {}
  double dt() const override { return dt_; }
  void setup(const SetupContext<D>& ctx) override { resize(ctx.particles.size()); }

  void step(StepContext<D>& ctx) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (v0_.size() != n) resize(n);
    const double h = dt_, h2 = 0.5 * dt_, h6 = dt_ / 6.0;
    Vec<D>* x = P.x.data();
    Vec<D>* v = P.v.data();
    const double* im = P.inv_mass.data();
    Vec<D>* v0 = v0_.data();
    Vec<D>* ax = accx_.data();  // v0 + 2 v1 + 2 v2 + v3
    Vec<D>* av = accv_.data();  // a0 + 2 a1 + 2 a2 + a3
    Vec<D>* d = disp_.data();   // displacement of the current x from x0

    // k1 on entry; stage 2 state: x0 + dt/2 v0, v0 + dt/2 a0
    const Vec<D>* f = P.f.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) {
        const double a = im[i] * f[i][k];
        v0[i][k] = v[i][k];
        ax[i][k] = v[i][k];
        av[i][k] = a;
        d[i][k] = h2 * v[i][k];
        x[i][k] += d[i][k];
        v[i][k] += h2 * a;
      }
    // Stages 2 and 3 differ only in the step to the next trial state: with k_s = (v_s, a_s)
    // accumulate k_s twice, then move to x0 + step v_s, v0 + step a_s.
    auto middle_stage = [&](double step) {
      ctx.forces.evaluate(Stage::Trial);
      const Vec<D>* fs = P.f.data();
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < D; ++k) {
          const double a = im[i] * fs[i][k];
          ax[i][k] += 2.0 * v[i][k];
          av[i][k] += 2.0 * a;
          const double dn = step * v[i][k];
          x[i][k] += dn - d[i][k];
          d[i][k] = dn;
          v[i][k] = v0[i][k] + step * a;
        }
    };
    middle_stage(h2);  // k2 = (v1, a1); stage 3 state: x0 + dt/2 v1, v0 + dt/2 a1
    middle_stage(h);   // k3 = (v2, a2); stage 4 state: x0 + dt v2, v0 + dt a2
    ctx.forces.evaluate(Stage::Trial);
    // k4 = (v3, a3); the new state
    f = P.f.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) {
        const double a = im[i] * f[i][k];
        const double sx = ax[i][k] + v[i][k];
        const double sv = av[i][k] + a;
        x[i][k] += h6 * sx - d[i][k];
        v[i][k] = v0[i][k] + h6 * sv;
      }
    ctx.forces.evaluate(Stage::Final);
  }

 private:
  void resize(std::size_t n) {
    v0_.assign(n, Vec<D>{});
    accx_.assign(n, Vec<D>{});
    accv_.assign(n, Vec<D>{});
    disp_.assign(n, Vec<D>{});
  }
  double dt_;
  std::vector<Vec<D>> v0_, accx_, accv_, disp_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "rk4", modmd::Kind::Integrator, "1.0",
    "classical 4th-order Runge-Kutta on (x, v): four force evaluations per step, not symplectic",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<RK4>(), modmd::factory3<RK4>()})
