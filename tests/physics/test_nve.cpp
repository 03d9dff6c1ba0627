// NVE with the shifted LJ potential, N = 4000, rho = 0.8442, T = 1.0 (docs/performance.md, energy conservation).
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
  double fast;   // standard deviation within 1-time-unit blocks: the shadow-energy fluctuation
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
variant = "shifted"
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
  // Within-block fluctuation: subtract each block's mean (1 time unit = 20 samples), which removes
  // the slow random walk caused by the force jump at the cutoff of the shifted potential (each
  // crossing of r_c changes the energy by O(dt)); what remains is the O(dt^2) fluctuation of
  // velocity Verlet's shadow energy.
  double fvar = 0;
  std::size_t cnt = 0;
  for (std::size_t b = 0; b + 20 <= e.size(); b += 20) {
    double m = 0;
    for (std::size_t i = b; i < b + 20; ++i) m += e[i] / 20;
    for (std::size_t i = b; i < b + 20; ++i) fvar += (e[i] - m) * (e[i] - m), ++cnt;
  }
  return {slope * (t.back() - t.front()), std::sqrt(var), std::sqrt(fvar / double(cnt))};
}
}  // namespace

TEST_CASE("NVE shifted LJ: no energy drift, fluctuations scale with dt^2") {
  const Stats a = run(0.005, 10000);
  const Stats b = run(0.0025, 20000);
  MESSAGE(fmt::format("dt=0.005: drift {:.3e}, fluctuation {:.3e} (within 1 tau: {:.3e}); dt=0.0025: drift {:.3e}, "
                      "fluctuation {:.3e} (within 1 tau: {:.3e}); ratio of the within-block fluctuations {:.2f}",
                      a.drift, a.fluct, a.fast, b.drift, b.fluct, b.fast, a.fast / b.fast));
  // No systematic drift: over 50 time units the fitted change stays within a few fluctuation
  // amplitudes (measured: docs/performance.md). The residual is the random walk from cutoff
  // crossings (the shifted potential's force jumps at r_c), not a heating trend; it shrinks only
  // like sqrt(dt), so it is bounded by the dt = 0.005 amplitude for both runs. The bound is set
  // by the spread of that walk: 20 runs of this scene at dt = 0.005 (seeds 1 - 9 and 99, with
  // and without re-sorting, which only changes the summation order) gave |drift| / fluctuation
  // from 0.07 to 6.8, of either sign, 1.2e-4 at most; a heating trend or a lost pair grows
  // beyond that within a few time units.
  CHECK(std::fabs(a.drift) < 8.0 * a.fluct);
  CHECK(std::fabs(b.drift) < 8.0 * a.fluct);
  // Second order: the shadow-energy fluctuation drops 4x when dt is halved.
  CHECK(a.fast / b.fast > 3.4);
  CHECK(a.fast / b.fast < 4.6);
}
