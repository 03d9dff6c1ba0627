// Equation of state of the LJ fluid against Johnson, Zollweg & Gubbins 1993 (jzg_eos.hpp; docs/lj.md).
// Simulation: the truncated potential with r_c = 3.0 plus the homogeneous tail corrections (which
// together stand for the full potential), NVT with the langevin thermostat, N = 500 (long) or
// N = 256 (smoke), dt = 0.002 (at dt = 0.005 the kinetic temperature of a stochastic thermostat
// on velocity Verlet is biased low by O(dt^2), about 1 % in this range: docs/thermostats.md),
// pressure from the thermo analyzer, mean and standard error by block averaging
// (core block_average, Flyvbjerg-Petersen).
// Tolerance: |p_sim - p_JZG| <= delta_EOS + 3 SE. JZG fit their EOS to simulation data and quote
// no single bound for the pressure; we take delta_EOS = 0.02 + 0.03 |p| (absolute plus 3 %
// relative) as the allowance for the fit and for the finite-size/cutoff effects, stated here
// so that it can be judged. State points: T = 0.9, 1.2 (below T_c ~ 1.31) and 2.0 (above), each
// at a vapour-side (rho < rho_c ~ 0.31) and a liquid-side density, outside the two-phase region.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "jzg_eos.hpp"
#include "scene_helpers.hpp"

using namespace modmd;

namespace {
struct Point {
  double T, rho;
};
struct Measured {
  double p, err, T;
};

Measured simulate(const Point& s, int cells, std::uint64_t equil, std::uint64_t prod, std::uint64_t seed) {
  const std::string scene = fmt::format(R"(
[system]
seed = {}
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [{}, {}, {}]
density = {}
[[init]]
plugin = "maxwell-boltzmann"
temperature = {}
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "lennard-jones"
cutoff = 3.0
variant = "truncated"
tail_correction = true
[integrator]
plugin = "velocity-verlet"
dt = 0.002
[thermostat]
plugin = "langevin"
temperature = {}
friction = 1.0
[[analyzer]]
plugin = "thermo"
every = 20
remove_com_dof = false
[run]
steps = {}
)",
                                        seed, cells, cells, cells, s.rho, s.T, s.T, equil + prod);
  std::vector<double> p, T;
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t step, double, double v) {
    if (step <= equil) return;
    if (name == "pressure") p.push_back(v);
    if (name == "temperature") T.push_back(v);
  };
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  sim.run(opts);
  const BlockEstimate bp = block_average(p), bt = block_average(T);
  return {bp.mean, bp.error, bt.mean};
}

void check_points(const std::vector<Point>& pts, int cells, std::uint64_t equil, std::uint64_t prod, double k) {
  std::uint64_t seed = 100;
  for (const Point& s : pts) {
    const Measured m = simulate(s, cells, equil, prod, seed++);
    const double ref = jzg::pressure(s.rho, s.T);
    const double tol = 0.02 + 0.03 * std::abs(ref) + k * m.err;
    MESSAGE(fmt::format("T = {:.2f} rho = {:.3f}: p = {:.4f} +- {:.4f} (T_sim {:.4f}), JZG {:.4f}, diff {:+.4f}, "
                        "tolerance {:.4f}",
                        s.T, s.rho, m.p, m.err, m.T, ref, m.p - ref, tol));
    CHECK(std::abs(m.p - ref) <= tol);
  }
}
}  // namespace

TEST_CASE("the coded JZG EOS: ideal-gas limit and a sanity value") {
  CHECK(jzg::pressure(1e-6, 2.0) == doctest::Approx(2e-6).epsilon(1e-4));
  // p(rho) is increasing on a supercritical isotherm
  double last = 0;
  for (double r = 0.05; r < 1.0; r += 0.05) {
    const double p = jzg::pressure(r, 2.0);
    CHECK(p > last);
    last = p;
  }
}

TEST_CASE("smoke: EOS at T = 2.0, N = 256") {
  check_points({{2.0, 0.1}, {2.0, 0.7}}, 4, 4000, 20000, 4.0);
}

TEST_CASE("long: EOS at 6 state points, N = 500") {
  check_points({{0.9, 0.01}, {0.9, 0.80}, {1.2, 0.05}, {1.2, 0.70}, {2.0, 0.10}, {2.0, 0.70}}, 5, 20000, 200000,
               3.0);
}
