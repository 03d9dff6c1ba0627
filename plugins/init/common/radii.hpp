#pragma once
// Radius distributions for polydisperse granular packings, shared by the `radii` initializer and
// the packers (lubachevsky-stillinger, soft-compress), beside the species of species.hpp.
//
//   distribution = "monodisperse"  R = mean_radius
//                  "uniform"       R uniform on [1 - width, 1 + width] * mean_radius  (width < 1)
//                  "gaussian"      R normal with mean mean_radius and standard deviation
//                                  width * mean_radius, truncated at R > 0 (redrawn until
//                                  positive); mean and variance of the truncated law in README
//                  "bidisperse"    two radii R_s and R_l = ratio * R_s with a number fraction
//                                  `fraction` of large ones (round(fraction * N) particles, chosen
//                                  at random), R_s (1 - fraction + fraction * ratio) = mean_radius
//   masses:   "unit"   m = 1 (or the packer's `mass`)
//             "volume" m = (R / mean_radius)^D (a mean-radius particle has mass 1, or `mass`)
// The parameter keys are the same in every plugin that uses them (distribution_params()).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <modmd/params.hpp>
#include <modmd/rng.hpp>
#include <string>
#include <vector>

namespace modmd::packing {

struct RadiusDistribution {
  enum class Kind { Monodisperse, Uniform, Gaussian, Bidisperse };
  Kind kind = Kind::Monodisperse;
  double mean = 1.0;      // mean_radius (for gaussian: the mean of the untruncated normal)
  double width = 0.0;     // uniform: relative half width; gaussian: relative standard deviation
  double ratio = 1.0;     // bidisperse: R_large / R_small
  double fraction = 0.5;  // bidisperse: number fraction of the large radius

  // The schema entries: `distribution` (optional when `required_distribution` is false, then
  // absent means "not used"), `width`, `ratio`, `fraction`. mean_radius is each plugin's own key.
  static std::vector<ParamSpec> params(bool required_distribution) {
    ParamSpec dist = param_string(
        "distribution", required_distribution ? std::optional<std::string>("monodisperse") : std::nullopt,
        "radius distribution: monodisperse | uniform (width) | gaussian (width) | bidisperse (ratio, fraction)",
        {"monodisperse", "uniform", "gaussian", "bidisperse"});
    if (!required_distribution) dist = optional_param(dist);
    return {dist,
            optional_param(param_float("width", std::nullopt, "",
                                       "relative width: uniform half width / mean (< 1); gaussian standard deviation / mean",
                                       0.0)),
            optional_param(positive(param_float("ratio", std::nullopt, "", "bidisperse: large / small radius"))),
            optional_param(param_float("fraction", std::nullopt, "",
                                       "bidisperse: number fraction of large particles (default 0.5)", 0.0, 1.0))};
  }

  static bool given(const Params& p) { return p.has("distribution"); }

  // Validates the combination; `mean` is the number mean radius wanted.
  static RadiusDistribution from(const Params& p, double mean) {
    RadiusDistribution d;
    d.mean = mean;
    if (!given(p)) {
      for (const char* k : {"width", "ratio", "fraction"})
        if (p.has(k)) throw ParamError(k, "only used with 'distribution'");
      return d;
    }
    const std::string& s = p.string("distribution");
    auto unused = [&](const char* key) {
      if (p.has(key)) throw ParamError(key, "not used by distribution = \"" + s + "\"");
    };
    if (s == "monodisperse") {
      d.kind = Kind::Monodisperse;
      unused("width"), unused("ratio"), unused("fraction");
    } else if (s == "uniform" || s == "gaussian") {
      d.kind = s == "uniform" ? Kind::Uniform : Kind::Gaussian;
      unused("ratio"), unused("fraction");
      if (!p.has("width")) throw ParamError("distribution", "distribution = \"" + s + "\" needs 'width'");
      d.width = p.number("width");
      if (d.kind == Kind::Uniform && !(d.width < 1.0))
        throw ParamError("width", "uniform: width must be < 1 (radii in [1 - width, 1 + width] * mean_radius)");
    } else {
      d.kind = Kind::Bidisperse;
      unused("width");
      if (!p.has("ratio")) throw ParamError("distribution", "distribution = \"bidisperse\" needs 'ratio'");
      d.ratio = p.number("ratio");
      d.fraction = p.has("fraction") ? p.number("fraction") : 0.5;
    }
    return d;
  }

  double small_radius() const { return mean / (1.0 - fraction + fraction * ratio); }

  // n radii drawn from rng. uniform and gaussian: independent draws; bidisperse: exactly
  // round(fraction * n) large radii at random places (a partial Fisher-Yates shuffle).
  std::vector<double> draw(std::size_t n, Rng& rng) const {
    std::vector<double> r(n, mean);
    switch (kind) {
      case Kind::Monodisperse:
        break;
      case Kind::Uniform:
        for (double& x : r) x = mean * (1.0 + width * (2.0 * rng.uniform() - 1.0));
        break;
      case Kind::Gaussian:
        for (double& x : r) {
          do x = mean * (1.0 + width * rng.normal());
          while (!(x > 0));
        }
        break;
      case Kind::Bidisperse: {
        const double rs = small_radius();
        std::fill(r.begin(), r.end(), rs);
        const auto nl = static_cast<std::size_t>(std::llround(fraction * static_cast<double>(n)));
        std::vector<std::uint32_t> idx(n);
        for (std::size_t i = 0; i < n; ++i) idx[i] = static_cast<std::uint32_t>(i);
        for (std::size_t k = 0; k < nl && k < n; ++k) {
          const std::size_t j = k + static_cast<std::size_t>(rng.uniform() * static_cast<double>(n - k));
          std::swap(idx[k], idx[std::min(j, n - 1)]);
          r[idx[k]] = ratio * rs;
        }
        break;
      }
    }
    return r;
  }

  // Rescales radii so that their number mean is exactly `m`.
  static void normalize(std::vector<double>& r, double m) {
    if (r.empty()) return;
    double s = 0;
    for (double x : r) s += x;
    s /= static_cast<double>(r.size());
    for (double& x : r) x *= m / s;
  }
};

// masses = "unit" | "volume": the mass of a particle of radius R.
struct MassRule {
  bool volume = false;
  double scale = 1.0;  // mass of a mean-radius particle
  double mean = 1.0;   // mean radius
  template <int D>
  double mass(double R) const {
    return volume ? scale * std::pow(R / mean, D) : scale;
  }
};

// Appends the distribution keys to a plugin's own schema.
inline std::vector<ParamSpec> with_distribution_params(std::vector<ParamSpec> own, bool required_distribution) {
  for (auto& s : RadiusDistribution::params(required_distribution)) own.push_back(std::move(s));
  return own;
}

}  // namespace modmd::packing
