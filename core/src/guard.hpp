#pragma once
// The divergence guard (docs/reliability.md): a run whose temperature or total energy leaves a
// bound stops like a run with a non-finite value, with the last state within the bound as its
// failure checkpoint. The temperature comes from the pass over the particles that the finite
// check makes after every step anyway (the sum of v^2 over every particle and axis: one more
// addition per element); the energy is checked only on steps that compute it anyway.
#include <cstddef>
#include <limits>
#include <string>

#include "modmd/scene.hpp"

namespace modmd {

class DivergenceGuard {
 public:
  // The default bound: the temperature at which the rms speed would carry the particles this
  // many times the box's shortest edge L in one step (sum v^2 > N (10 L / dt)^2). A diverging
  // run grows exponentially and passes it within a few steps; a healthy one stays far below
  // (20 particles in a harmonic trap that fills a box of 4, velocity Verlet at omega dt = 1.99,
  // just below its stability limit: 140 times). An integrator whose velocities swell near its
  // limit (symplectic Euler: 5 times below at omega dt = 1.9, above at 1.99) meets it in the last
  // few percent before the limit, where a stability study turns the guard off
  // (max_temperature = inf).
  static constexpr double kDefaultEdgesPerStep = 10;

  // At the start of a run. The guard's temperature is sum v^2 / (D sum 1/m): the kinetic
  // temperature (k_B = 1) for equal masses, and its expectation under equipartition for unequal
  // ones.
  void setup(const SceneSettings& s, int dimension, std::size_t particles, double sum_inv_mass,
             double shortest_edge, double dt);

  // sum_v2: the sum of v^2 after a step (O(1) per step).
  bool temperature_within(double sum_v2) const { return sum_v2 <= max_sum_v2_; }
  std::string temperature_failure(double sum_v2) const;

  bool watches_energy() const { return max_drift_ > 0; }
  // The total energy per particle on a step that computed it: "" while within the bound (the
  // first finite one is the reference), else what left it. Non-finite energies are the finite
  // check's to report.
  std::string energy_failure(double energy_per_particle);
  // The reference energy (NaN until the first sample), kept in checkpoints.
  double reference_energy = std::numeric_limits<double>::quiet_NaN();

 private:
  double temperature(double sum_v2) const { return sum_v2 / dof_; }
  double max_sum_v2_ = std::numeric_limits<double>::infinity();
  double dof_ = 1;  // D sum 1/m
  bool default_bound_ = true;
  double shortest_edge_ = 0, dt_ = 0;
  double max_drift_ = 0;
};

}  // namespace modmd
