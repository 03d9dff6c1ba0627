#include "guard.hpp"

#include <fmt/format.h>

#include <cmath>

namespace modmd {

void DivergenceGuard::setup(const SceneSettings& s, int dimension, std::size_t particles, double sum_inv_mass,
                            double shortest_edge, double dt) {
  dof_ = dimension * sum_inv_mass;
  default_bound_ = !s.max_temperature;
  shortest_edge_ = shortest_edge;
  dt_ = dt;
  max_drift_ = s.max_energy_drift;
  if (s.max_temperature) max_sum_v2_ = *s.max_temperature * dof_;
  else if (dt > 0) max_sum_v2_ = static_cast<double>(particles) * std::pow(kDefaultEdgesPerStep * shortest_edge / dt, 2);
  else max_sum_v2_ = std::numeric_limits<double>::infinity();  // no steps: nothing moves
}

std::string DivergenceGuard::temperature_failure(double sum_v2) const {
  const std::string bound =
      default_bound_ ? fmt::format("{:.4g} (the default of [run] max_temperature: the rms speed would carry the "
                                   "particles {:g} times the box's shortest edge, {:.4g}, in one step of {:.4g})",
                                   temperature(max_sum_v2_), kDefaultEdgesPerStep, shortest_edge_, dt_)
                     : fmt::format("{:.4g} ([run] max_temperature)", temperature(max_sum_v2_));
  return fmt::format("the temperature {:.4g} (sum of v^2 / (D sum of 1/m)) is above the bound {}: the run diverges "
                     "(time step too large, overlapping particles, a force too stiff?)",
                     temperature(sum_v2), bound);
}

std::string DivergenceGuard::energy_failure(double e) {
  if (!watches_energy() || !std::isfinite(e)) return "";
  if (std::isnan(reference_energy)) reference_energy = e;
  if (std::fabs(e - reference_energy) <= max_drift_) return "";
  return fmt::format("the total energy per particle {:.6g} is {:.4g} from {:.6g}, the run's first energy sample, "
                     "more than [run] max_energy_drift = {:.4g}: the run diverges (time step too large?)",
                     e, e - reference_energy, reference_energy, max_drift_);
}

}  // namespace modmd
