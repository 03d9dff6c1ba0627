#pragma once
// Rotation of grains: the per-particle fields "angular_velocity" and "torque" (fields::rotational
// components: 3 in 3D, 1 in 2D, the rotation in the plane) exist only when a component provides
// them (the frictional contact forces do). The moment of inertia is the "moment_of_inertia" field
// when it exists, else that of a solid sphere (3D, I = 2/5 m R^2) or a disc (2D, I = 1/2 m R^2)
// from the mass and the "radius" field. Integrators that integrate the rotation (velocity Verlet)
// kick omega with torque / I as they kick v with f / m; thermo reports the rotational kinetic
// energy.
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include "modmd/parallel.hpp"
#include "modmd/particles.hpp"

namespace modmd::rotation {

template <int D>
inline constexpr int components = fields::rotational<D>;
// I / (m R^2): solid sphere (3D), disc (2D).
template <int D>
inline constexpr double shape_factor = D == 3 ? 0.4 : 0.5;

template <int D>
bool present(const Particles<D>& P) {
  return P.has_field(fields::angular_velocity) && P.has_field(fields::torque);
}

// 1 / I of particle i.
template <int D>
class InverseInertia {
 public:
  explicit InverseInertia(const Particles<D>& P) : inv_mass_(P.inv_mass.data()) {
    if (P.has_field(fields::moment_of_inertia)) inertia_ = P.field(fields::moment_of_inertia).data();
    else if (P.has_field(fields::radius)) radius_ = P.field(fields::radius).data();
    else throw std::runtime_error("rotating particles need the 'radius' or the 'moment_of_inertia' field");
  }
  double operator()(std::size_t i) const {
    if (inertia_) return 1.0 / inertia_[i];
    return inv_mass_[i] / (shape_factor<D> * radius_[i] * radius_[i]);
  }

 private:
  const double* inv_mass_;
  const double* inertia_ = nullptr;
  const double* radius_ = nullptr;
};

// omega += h torque / I (a kick of length h).
template <int D>
void kick(Particles<D>& P, double h) {
  constexpr int R = components<D>;
  const InverseInertia<D> inv_I(P);
  double* w = P.field(fields::angular_velocity).data();
  const double* t = P.field(fields::torque).data();
  parallel_for(P.size(), [&](std::size_t i) {
    const double c = h * inv_I(i);
    for (int k = 0; k < R; ++k) w[R * i + k] += c * t[R * i + k];
  });
}

// sum_i I_i |omega_i|^2 / 2.
template <int D>
double kinetic_energy(const Particles<D>& P) {
  constexpr int R = components<D>;
  const InverseInertia<D> inv_I(P);
  const double* w = P.field(fields::angular_velocity).data();
  double K = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    double w2 = 0;
    for (int k = 0; k < R; ++k) w2 += w[R * i + k] * w[R * i + k];
    K += 0.5 * w2 / inv_I(i);
  }
  return K;
}

}  // namespace modmd::rotation
