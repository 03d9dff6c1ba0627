#pragma once
#include <cmath>
#include <optional>
#include <string>
#include <vector>

namespace modmd {

// The physical units of the reduced (Lennard-Jones) units, for the output's trajectory
// ([output] units; docs/pipeline.md): the length, energy and mass scales in GROMACS' units
// (nm, kJ/mol, u), from which the time unit comes out in ps and velocities in nm/ps.
struct PhysicalUnits {
  std::string name;  // "argon" or "custom"
  double sigma_nm = 1;
  double epsilon_kj_mol = 1;
  double mass_u = 1;
  // tau = sigma sqrt(m / epsilon); with nm, u and kJ/mol this is in ps.
  double tau_ps() const { return sigma_nm * std::sqrt(mass_u / epsilon_kj_mol); }
  double velocity_nm_ps() const { return sigma_nm / tau_ps(); }
};

// [output] units = "argon": sigma = 0.3405 nm, epsilon / k_B = 119.8 K (0.99607 kJ/mol),
// m = 39.948 u, so tau = 2.156 ps.
inline PhysicalUnits argon_units() { return {"argon", 0.3405, 119.8 * 0.0083144626, 39.948}; }

// [output] units = "custom" with unit_scales = [sigma in nm, epsilon in kJ/mol, mass in u].
inline PhysicalUnits custom_units(const std::vector<double>& scales) {
  return {"custom", scales.at(0), scales.at(1), scales.at(2)};
}

}  // namespace modmd
