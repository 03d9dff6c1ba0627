// Block averages of the scalar time series (modmd/observables.hpp).
#include <algorithm>
#include <cmath>
#include <vector>

#include "modmd/observables.hpp"

namespace modmd {
namespace {

// The standard error at each blocking level l, err_l = sqrt(var_l / (n_l - 1)), its uncertainty
// err_l / sqrt(2 (n_l - 1)) and the block length, while a level has at least 4 blocks.
struct BlockingLevels {
  std::vector<double> error, uncertainty;
  std::vector<std::size_t> length;
};

double sum_of_squares_about(const std::vector<double>& x, double mean) {
  double var = 0;
  for (double v : x) var += (v - mean) * (v - mean);
  return var;
}

// Leaves in x the series at the first level too short to block.
BlockingLevels blocking_levels(std::vector<double>& x, double mean) {
  BlockingLevels levels;
  std::size_t block = 1;
  while (x.size() >= 4) {
    const double n = static_cast<double>(x.size());
    const double var = sum_of_squares_about(x, mean) / n;
    levels.error.push_back(std::sqrt(var / (n - 1)));
    levels.uncertainty.push_back(levels.error.back() / std::sqrt(2.0 * (n - 1)));
    levels.length.push_back(block);
    std::vector<double> halved(x.size() / 2);
    for (std::size_t i = 0; i < halved.size(); ++i) halved[i] = 0.5 * (x[2 * i] + x[2 * i + 1]);
    x.swap(halved);
    block *= 2;
  }
  return levels;
}

// The plateau: the first level whose error agrees with every later one within their
// uncertainty. The last level has no later ones, so there always is one.
std::size_t plateau(const BlockingLevels& levels) {
  const auto& err = levels.error;
  const auto& unc = levels.uncertainty;
  std::size_t l = 0;
  for (; l + 1 < err.size(); ++l) {
    bool flat = true;
    for (std::size_t m = l + 1; m < err.size(); ++m)
      if (err[m] > err[l] + 2.0 * std::max(unc[l], unc[m])) flat = false;
    if (flat) break;
  }
  return l;
}

}  // namespace

BlockEstimate block_average(std::span<const double> series) {
  BlockEstimate b;
  b.samples = series.size();
  if (series.empty()) return b;
  std::vector<double> x(series.begin(), series.end());
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  b.mean = mean;
  const BlockingLevels levels = blocking_levels(x, mean);
  if (levels.error.empty()) {  // too short to block: the naive estimate
    const double n = static_cast<double>(x.size());
    b.error = n > 1 ? std::sqrt(sum_of_squares_about(x, mean) / (n * (n - 1))) : 0.0;
    return b;
  }
  const std::size_t pick = plateau(levels);
  b.error = levels.error[pick];
  b.block = levels.length[pick];
  return b;
}

}  // namespace modmd
