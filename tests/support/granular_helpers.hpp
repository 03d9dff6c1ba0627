#pragma once
// Shared by the granular tests: a scene loaded into a Simulation with its scalar series,
// momentum, sample moments and the 5-standard-error moment check.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <memory>
#include <numeric>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "scene_helpers.hpp"

namespace granular_test {
using namespace modmd;
constexpr double kPi = 3.14159265358979323846;

template <int D>
struct Loaded {
  Scene scene;
  std::unique_ptr<Simulation<D>> sim;
  std::map<std::string, std::vector<std::pair<double, double>>> series;  // name -> (time, value)
  explicit Loaded(const std::string& toml, bool init = true) : scene(test::scene_from(toml)) {
    sim = std::make_unique<Simulation<D>>(scene);
    if (init) sim->initialize();
  }
  Particles<D>& p() { return sim->particles(); }
  Box<D>& box() { return sim->box(); }
  RunSummary run() {
    RunOptions o;
    o.on_scalar = [&](const std::string& name, std::uint64_t, double t, double v) { series[name].push_back({t, v}); };
    return sim->run(o);
  }
  double last(const std::string& name) {
    REQUIRE_MESSAGE(series.count(name), "no observable " << name);
    return series[name].back().second;
  }
};

template <int D>
inline Vec<D> momentum(const Particles<D>& P, double* mass = nullptr, double* abs_sum = nullptr) {
  Vec<D> m{};
  double M = 0, a = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    for (int k = 0; k < D; ++k) {
      m[k] += P.v[i][k] / P.inv_mass[i];
      a += std::abs(P.v[i][k]) / P.inv_mass[i];
    }
    M += 1.0 / P.inv_mass[i];
  }
  if (mass) *mass = M;
  if (abs_sum) *abs_sum = a;
  return m;
}

struct Moments {
  double mean = 0, var = 0, m4 = 0;
  std::size_t n = 0;
};
inline Moments moments(const std::vector<double>& x) {
  Moments m;
  m.n = x.size();
  for (double v : x) m.mean += v;
  m.mean /= double(m.n);
  for (double v : x) {
    const double d = v - m.mean;
    m.var += d * d;
    m.m4 += d * d * d * d;
  }
  m.var /= double(m.n - 1);
  m.m4 /= double(m.n);
  return m;
}
// mean within 5 standard errors of mu, variance within 5 standard errors of var
// (standard error of the sample variance: sqrt((m4 - var^2) / n)).
inline void check_moments(const std::vector<double>& x, double mu, double var, const char* what) {
  const Moments m = moments(x);
  const double se_mean = std::sqrt(var / double(m.n));
  const double se_var = std::sqrt(std::max(m.m4 - m.var * m.var, 0.0) / double(m.n));
  MESSAGE(fmt::format("{}: N = {}, mean {:.6f} (reference {:.6f}, 5 se {:.1e}), variance {:.6f} (reference {:.6f}, 5 se {:.1e})",
                      what, m.n, m.mean, mu, 5 * se_mean, m.var, var, 5 * se_var));
  CHECK(std::abs(m.mean - mu) < 5 * se_mean + 1e-15);
  CHECK(std::abs(m.var - var) < 5 * se_var + 1e-15);
}
}  // namespace granular_test
