#pragma once
// Symplectic splitting integrators in kick-drift form (Hairer, Lubich & Wanner,
// Geometric Numerical Integration, 2nd ed., ch. II.5 and V.3):
//
//   v += b[0] dt f/m;  x += a[0] dt v;  (evaluate)  v += b[1] dt f/m;  x += a[1] dt v;  ...
//   x += a[m-1] dt v;  (final evaluation)  v += b[m] dt f/m
//
// with m drifts and m + 1 kicks. The first kick uses the forces on entry (the previous step's
// final evaluation), so one step costs m force evaluations: m - 1 trial evaluations after the
// inner drifts and the final one at the new positions. A kick with b = 0 is skipped.
// Shared by symplectic-euler, leapfrog, yoshida4, forest-ruth and omelyan4 (this directory has
// no CMakeLists.txt: it is not a plugin).
#include <modmd/plugin.hpp>

#include <array>
#include <cstddef>

namespace modmd::splitting {

template <int D, std::size_t M>
class Splitting : public Integrator<D> {
 public:
  // a: drift coefficients (m of them), b: kick coefficients (m + 1), both in units of dt.
  Splitting(double dt, const std::array<double, M>& a, const std::array<double, M + 1>& b) : dt_(dt) {
    for (std::size_t s = 0; s < M; ++s) a_[s] = a[s] * dt;
    for (std::size_t s = 0; s <= M; ++s) b_[s] = b[s] * dt;
  }
  double dt() const override { return dt_; }

  void step(StepContext<D>& ctx) override {
    auto& P = ctx.particles;
    kick(P, b_[0]);
    for (std::size_t s = 0; s < M; ++s) {
      drift(P, a_[s]);
      ctx.forces.evaluate(s + 1 == M ? Stage::Final : Stage::Trial);
      kick(P, b_[s + 1]);
    }
  }

 private:
  static void kick(Particles<D>& P, double h) {
    if (h == 0.0) return;
    const std::size_t n = P.size();
    Vec<D>* v = P.v.data();
    const Vec<D>* f = P.f.data();
    const double* im = P.inv_mass.data();
    for (std::size_t i = 0; i < n; ++i) {
      const double c = h * im[i];
      for (int k = 0; k < D; ++k) v[i][k] += c * f[i][k];
    }
  }
  static void drift(Particles<D>& P, double h) {
    const std::size_t n = P.size();
    Vec<D>* x = P.x.data();
    const Vec<D>* v = P.v.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) x[i][k] += h * v[i][k];
  }

  double dt_;
  std::array<double, M> a_{};
  std::array<double, M + 1> b_{};
};

}  // namespace modmd::splitting
