#pragma once
// Radius species shared by the packing initializers (lubachevsky-stillinger, soft-compress):
// `radii` (relative radii) and `fractions` (number fractions, default equal), validated once, and
// the per-particle radii in species order with a prescribed number-mean radius.
#include <algorithm>
#include <cmath>
#include <modmd/params.hpp>
#include <numeric>
#include <vector>

namespace modmd::packing {

struct Species {
  std::vector<double> radii, fractions;

  static Species from(const Params& p) {
    Species s;
    s.radii = p.numbers("radii");
    s.fractions = p.has("fractions") ? p.numbers("fractions") : std::vector<double>(s.radii.size(), 1.0);
    if (s.fractions.size() != s.radii.size()) throw ParamError("fractions", "give one fraction per entry of 'radii'");
    for (double f : s.fractions)
      if (!(f >= 0)) throw ParamError("fractions", "fractions must be >= 0");
    if (std::accumulate(s.fractions.begin(), s.fractions.end(), 0.0) <= 0)
      throw ParamError("fractions", "at least one fraction must be > 0");
    for (double r : s.radii)
      if (!(r > 0)) throw ParamError("radii", "relative radii must be > 0");
    return s;
  }

  // n radii, species after species in the given fractions, scaled to the number mean `mean`.
  std::vector<double> particle_radii(std::size_t n, double mean) const {
    std::vector<double> out;
    out.reserve(n);
    const double ftot = std::accumulate(fractions.begin(), fractions.end(), 0.0);
    double acc = 0;
    for (std::size_t s = 0; s < radii.size(); ++s) {
      acc += fractions[s] / ftot;
      const std::size_t upto =
          s + 1 == radii.size() ? n : std::min(n, static_cast<std::size_t>(std::llround(acc * static_cast<double>(n))));
      while (out.size() < upto) out.push_back(radii[s]);
    }
    const double m = std::accumulate(out.begin(), out.end(), 0.0) / static_cast<double>(n);
    for (double& r : out) r *= mean / m;
    return out;
  }
};

}  // namespace modmd::packing
