#pragma once
#include <cstddef>
#include <span>
#include <string>

namespace modmd {

// Mean and standard error of a correlated time series by blocking (Flyvbjerg & Petersen,
// J. Chem. Phys. 91, 461 (1989)): the series is halved repeatedly (pairwise averages); the error
// at each level is sigma_l / sqrt(n_l - 1), and the block size is chosen automatically as the
// first level whose error agrees with every later one within their statistical uncertainty
// (the plateau). `block` is the block length in samples at that level.
struct BlockEstimate {
  double mean = 0;
  double error = 0;
  std::size_t block = 1;
  std::size_t samples = 0;
};
BlockEstimate block_average(std::span<const double> series);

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
