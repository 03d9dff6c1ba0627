// NVE with the shifted LJ potential, N = 4000, rho = 0.8442, T = 1.0 (the core issue's test).
// Reference: a symplectic integrator conserves a shadow energy, so the total energy must show
// no drift beyond its fluctuations, and the fluctuation amplitude scales as dt^2 (velocity
// Verlet is second order): halving dt must shrink it about 4x.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
struct Stats {
  double drift;  // fitted slope x duration
  double fluct;  // standard deviation about the linear fit
};
Stats run(double dt, std::uint64_t steps) {
  const std::string scene = fmt::format(R"(
[system]
seed = 99
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [10, 10, 10]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
shift = true
[integrator]
plugin = "velocity-verlet"
dt = {}
[[analyzer]]
plugin = "thermo"
every = {}
[run]
steps = {}
)",
                                        dt, steps / 1000, steps);
  std::vector<double> t, e;
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t, double time, double v) {
    if (name == "total_energy" && time >= 5.0) {  // skip the melting of the lattice
      t.push_back(time);
      e.push_back(v);
    }
  };
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  sim.run(opts);
  const double n = double(t.size());
  double mt = 0, me = 0;
  for (std::size_t i = 0; i < t.size(); ++i) mt += t[i] / n, me += e[i] / n;
  double stt = 0, ste = 0;
  for (std::size_t i = 0; i < t.size(); ++i) stt += (t[i] - mt) * (t[i] - mt), ste += (t[i] - mt) * (e[i] - me);
  const double slope = ste / stt;
  double var = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double r = e[i] - me - slope * (t[i] - mt);
    var += r * r / n;
  }
  return {slope * (t.back() - t.front()), std::sqrt(var)};
}
}  // namespace

TEST_CASE("NVE shifted LJ: no energy drift, fluctuations scale with dt^2") {
  const Stats a = run(0.005, 10000);
  const Stats b = run(0.0025, 20000);
  MESSAGE(fmt::format("dt=0.005: drift {:.3e}, fluctuation {:.3e}; dt=0.0025: drift {:.3e}, fluctuation {:.3e}; "
                      "ratio {:.2f}",
                      a.drift, a.fluct, b.drift, b.fluct, a.fluct / b.fluct));
  // drift over the run smaller than the fluctuation amplitude (measured: see docs/performance.md)
  CHECK(std::fabs(a.drift) < 2.0 * a.fluct);
  CHECK(std::fabs(b.drift) < 2.0 * b.fluct);
  CHECK(a.fluct / b.fluct > 3.0);
  CHECK(a.fluct / b.fluct < 5.3);
}
