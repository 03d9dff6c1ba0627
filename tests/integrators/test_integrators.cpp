// Integrator plugins against exact results:
//  - the contract: one accept() per step at the final stage, no energy at trial stages (the core
//    tests' probe-force checks it from inside), force evaluations per step;
//  - gsl-ode matches the exact harmonic-oscillator solution to its tolerance;
//  - 10^6 steps of the oscillator (omega = 1, dt = 0.01): velocity Verlet's energy error stays
//    below its analytic bound (omega dt)^2/4 / (1 - (omega dt)^2/4); explicit Euler's energy grows
//    exactly as (1 + omega^2 dt^2)^n; RK4's decays as |R(i omega dt)|^(2n) with
//    |R(iz)|^2 = 1 - z^6/72 + z^8/576 (slowly: relative loss 1.4e-8 after 10^6 steps).
#include <doctest/doctest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
std::string oscillator(const std::string& integrator, double dt, std::uint64_t steps, std::uint64_t every,
                       const std::string& extra = "", const std::string& run_extra = "") {
  // one particle, k = 1, m = 1: x0 = c + (0.5, 0, 0), v0 = 0 set by hand after initialize()
  return fmt::format(R"(
[box]
lengths = [4.0, 4.0, 4.0]
periodic = false
[[init]]
plugin = "random"
count = 1
[[force]]
plugin = "harmonic-trap"
k = 1.0
center = [2.0, 2.0, 2.0]
[integrator]
plugin = "{}"
dt = {}
{}
[[analyzer]]
plugin = "thermo"
every = {}
[run]
steps = {}
{}
)",
                     integrator, dt, extra, every, steps, run_extra);
}

struct Series {
  std::vector<double> t, e;
  RunSummary sum;
  Vec<3> x, v;
};
Series run_oscillator(const std::string& integrator, double dt, std::uint64_t steps, std::uint64_t every,
                      const std::string& extra = "", const std::string& run_extra = "") {
  Simulation<3> sim(test::scene_from(oscillator(integrator, dt, steps, every, extra, run_extra)));
  sim.initialize();
  sim.particles().x[0] = {2.5, 2.0, 2.0};
  sim.particles().v[0] = {0.0, 0.3, 0.0};
  Series s;
  RunOptions o;
  o.on_scalar = [&](const std::string& n, std::uint64_t, double t, double v) {
    if (n == "total_energy") s.t.push_back(t), s.e.push_back(v);
  };
  s.sum = sim.run(o);
  s.x = sim.particles().x[0];
  s.v = sim.particles().v[0];
  return s;
}
}  // namespace

TEST_CASE("every integrator commits force history once per step, at the final stage") {
  const std::pair<const char*, int> evals[] = {{"euler", 1},    {"symplectic-euler", 1}, {"velocity-verlet", 1},
                                               {"leapfrog", 2}, {"rk4", 4},              {"yoshida4", 3},
                                               {"forest-ruth", 4}, {"omelyan4", 4},      {"gsl-ode", -1}};
  for (auto [name, per_step] : evals) {
    const std::string sc = fmt::format(R"(
[plugins]
path = ["{}"]
[box]
lengths = [5.0, 5.0, 5.0]
[[init]]
plugin = "random"
count = 10
[[force]]
plugin = "probe-force"
energy_every = 7
[[force]]
plugin = "harmonic-trap"
[integrator]
plugin = "{}"
dt = 0.01
[[analyzer]]
plugin = "thermo"
every = 7
[run]
steps = 30
)",
                                       PROBE_DIR, name);
    Simulation<3> sim(test::scene_from(sc));
    sim.initialize();
    RunSummary s;
    CHECK_NOTHROW(s = sim.run());  // the probe throws on any violation of the contract
    if (per_step > 0) CHECK_MESSAGE(s.force_evaluations == 1 + 30 * std::uint64_t(per_step), name);
    else CHECK(s.force_evaluations > 1 + 30 * 2);
  }
}

TEST_CASE("gsl-ode reaches the exact oscillator solution to its tolerance, with every stepper") {
  for (const char* stepper : {"rk8pd", "rkf45", "msadams"}) {
    const double T = 10.0;
    const Series s = run_oscillator("gsl-ode", 0.1, 100, 100, fmt::format("stepper = \"{}\"", stepper));
    const double xe = 2.0 + 0.5 * std::cos(T), ye = 2.0 + 0.3 * std::sin(T);
    const double err = std::hypot(s.x[0] - xe, s.x[1] - ye);
    MESSAGE(fmt::format("gsl-ode {}: error {:.3e} after T = 10 with {} force evaluations", stepper, err,
                        s.sum.force_evaluations));
    CHECK(err < 1e-9);
  }
}

TEST_CASE("10^6 oscillator steps: VV bounded, Euler (1 + w^2 dt^2)^n, RK4 slow decay") {
  const double dt = 0.01, z2 = dt * dt;
  const std::uint64_t n = 1000000;
  {
    const Series s = run_oscillator("velocity-verlet", dt, n, 100);
    const double bound = (z2 / 4) / (1 - z2 / 4);
    double worst = 0;
    for (double e : s.e) worst = std::max(worst, std::fabs(e / s.e.front() - 1));
    MESSAGE(fmt::format("VV: max relative energy error {:.4e} over 1e6 steps, bound {:.4e}", worst, bound));
    CHECK(worst <= bound * (1 + 1e-6));
    // The bound is what one coordinate reaches (E oscillates between H~ and H~ / (1 - (w dt)^2/4),
    // H~ = (v^2 + w^2 x^2 (1 - (w dt)^2/4)) / 2 conserved); two coordinates out of phase stay below.
    CHECK(worst > 0.3 * bound);
    // bounded: the second half of the run is no worse than the first
    double w1 = 0, w2 = 0;
    for (std::size_t i = 0; i < s.e.size(); ++i)
      (i < s.e.size() / 2 ? w1 : w2) = std::max(i < s.e.size() / 2 ? w1 : w2, std::fabs(s.e[i] / s.e.front() - 1));
    CHECK(w2 < 1.01 * w1);
  }
  {
    // (Euler's growth is the measurement: the divergence guard, which would stop it, is off)
    const Series s = run_oscillator("euler", dt, n, 1000, "", "max_temperature = inf");
    double worst = 0;
    for (std::size_t i = 0; i < s.e.size(); ++i) {
      const double k = std::round(s.t[i] / dt);
      const double expect = std::exp(k * std::log1p(z2));
      worst = std::max(worst, std::fabs(s.e[i] / s.e.front() / expect - 1));
    }
    MESSAGE(fmt::format("Euler: E(n)/E(0) = {:.4e} after 1e6 steps, (1 + w^2 dt^2)^n = {:.4e}; worst relative "
                        "deviation from the formula {:.3e}",
                        s.e.back() / s.e.front(), std::exp(double(n) * std::log1p(z2)), worst));
    CHECK(worst < 1e-6);
  }
  {
    const Series s = run_oscillator("rk4", dt, n, 1000);
    const double z = dt;
    const double per_step = 1 - std::pow(z, 6) / 72 + std::pow(z, 8) / 576;
    const double expect = std::pow(per_step, double(n));
    const double got = s.e.back() / s.e.front();
    MESSAGE(fmt::format("RK4: E(n)/E(0) - 1 = {:.4e} after 1e6 steps, formula {:.4e}", got - 1, expect - 1));
    CHECK(got < 1.0);  // decays
    CHECK((got - 1) == doctest::Approx(expect - 1).epsilon(0.02));
    for (std::size_t i = 1; i < s.e.size(); ++i) CHECK(s.e[i] <= s.e[i - 1] * (1 + 1e-15));  // monotonically
  }
}
