#pragma once
#include <span>
#include <string>

namespace modmd {

// Where analyzers put what they measure. Each name becomes /observables/<name>/{step,time,value}
// in the H5MD output. Energies are per particle (LAMMPS-style normalisation).
class ObservableSink {
 public:
  virtual ~ObservableSink();
  virtual void scalar(const std::string& name, double value, const std::string& unit = "") = 0;
  // A fixed-length vector per sample (histograms, profiles); the length must not change.
  virtual void vector(const std::string& name, std::span<const double> values,
                      const std::string& unit = "") = 0;
};

}  // namespace modmd
