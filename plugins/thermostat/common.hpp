#pragma once
// Shared by the thermostat plugins: kinetic energy, degrees of freedom, velocity scaling.
#include <cstddef>
#include <modmd/particles.hpp>
#include <modmd/vec.hpp>

namespace modmd::thermostat {

template <int D>
double kinetic_energy(const Particles<D>& P) {
  double twoK = 0;
  for (std::size_t i = 0; i < P.size(); ++i) twoK += dot<D>(P.v[i], P.v[i]) / P.inv_mass[i];
  return 0.5 * twoK;
}

// N_f = D (N - 1) when the total momentum is conserved (global velocity scaling keeps it), else D N;
// the same convention as the thermo analyzer's remove_com_dof.
template <int D>
double degrees_of_freedom(const Particles<D>& P, bool remove_com) {
  const double n = static_cast<double>(P.size());
  return D * (remove_com && P.size() > 1 ? n - 1 : n);
}

template <int D>
void scale_velocities(Particles<D>& P, double s) {
  for (auto& v : P.v)
    for (int k = 0; k < D; ++k) v[k] *= s;
}

}  // namespace modmd::thermostat
