// The drift-removal thermostat (docs/granular-observables.md): total momentum 0 afterwards,
// relative velocities unchanged, the removed kinetic energy M |V|^2 / 2.
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

namespace {
std::string drift_scene(const std::string& thermostat, int steps) {
  return fmt::format(R"(
[system]
seed = 8
[box]
lengths = [10.0, 10.0, 10.0]
[[init]]
plugin = "random"
count = 500
[[init]]
plugin = "radii"
distribution = "uniform"
width = 0.3
mass = "volume"
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.01
{}
[[analyzer]]
plugin = "thermo"
every = 1
[run]
steps = {}
)",
                     thermostat, steps);
}
// Adds the drift (3, -2, 1) to every particle (maxwell-boltzmann leaves zero momentum).
void add_drift(Particles<3>& P) {
  for (auto& v : P.v) v = {v[0] + 3.0, v[1] - 2.0, v[2] + 1.0};
}
}  // namespace

TEST_CASE("drift-removal: zero total momentum, relative velocities unchanged, removed energy") {
  Loaded<3> l(drift_scene("[thermostat]\nplugin = \"drift-removal\"", 1));
  add_drift(l.p());
  double M = 0;
  const Vec<3> p0 = momentum(l.p(), &M);
  CHECK(p0[0] == doctest::Approx(3.0 * M));  // the masses differ (volume masses): a mass-weighted mean
  const std::vector<Vec<3>> v0 = l.p().v;
  l.run();  // free flight: only the thermostat changes velocities
  double a = 0;
  const Vec<3> p1 = momentum(l.p(), nullptr, &a);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(p1[k]) < 1e-13 * a);
  const auto& v1 = l.p().v;
  double worst = 0;
  for (std::size_t i = 1; i < v1.size(); ++i)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs((v1[i][k] - v1[0][k]) - (v0[i][k] - v0[0][k])));
  CHECK(worst < 1e-13);
  // V = (3, -2, 1): |V| = sqrt(14), removed kinetic energy M |V|^2 / 2 per particle
  CHECK(l.last("drift_speed") == doctest::Approx(std::sqrt(14.0)).epsilon(1e-12));
  CHECK(l.last("drift_energy_removed") == doctest::Approx(0.5 * M * 14.0 / 500.0).epsilon(1e-12));
}

TEST_CASE("drift-removal: every = 2 skips step 1; axes = [\"z\"] removes only z") {
  {
    Loaded<3> l(drift_scene("[thermostat]\nplugin = \"drift-removal\"\nevery = 2", 1));
    add_drift(l.p());
    double M = 0;
    const Vec<3> p0 = momentum(l.p(), &M);
    l.run();
    const Vec<3> p1 = momentum(l.p());
    for (int k = 0; k < 3; ++k) CHECK(p1[k] == doctest::Approx(p0[k]).epsilon(1e-12));
  }
  {
    Loaded<3> l(drift_scene("[thermostat]\nplugin = \"drift-removal\"\nevery = 2", 2));
    add_drift(l.p());
    l.run();
    double a = 0;
    const Vec<3> p1 = momentum(l.p(), nullptr, &a);
    for (int k = 0; k < 3; ++k) CHECK(std::abs(p1[k]) < 1e-13 * a);
  }
  {
    Loaded<3> l(drift_scene("[thermostat]\nplugin = \"drift-removal\"\naxes = [\"z\"]", 1));
    add_drift(l.p());
    double M = 0, a = 0;
    momentum(l.p(), &M);
    l.run();
    const Vec<3> p1 = momentum(l.p(), nullptr, &a);
    CHECK(p1[0] == doctest::Approx(3.0 * M).epsilon(1e-12));
    CHECK(p1[1] == doctest::Approx(-2.0 * M).epsilon(1e-12));
    CHECK(std::abs(p1[2]) < 1e-13 * a);
  }
  CHECK_THROWS_AS(Loaded<3>(drift_scene("[thermostat]\nplugin = \"drift-removal\"\naxes = [\"w\"]", 1)), SceneError);
}

TEST_CASE("drift-removal: after langevin in a [[thermostat]] list the momentum stays zero") {
  // langevin alone changes the total momentum (its noise is per particle); followed by drift
  // removal in the same step the momentum is zero after every step.
  Loaded<3> alone(drift_scene("[thermostat]\nplugin = \"langevin\"\ntemperature = 1.0", 50));
  alone.run();
  const Vec<3> pa = momentum(alone.p());
  CHECK(std::sqrt(dot<3>(pa, pa)) > 1.0);
  Loaded<3> both(drift_scene("[[thermostat]]\nplugin = \"langevin\"\ntemperature = 1.0\n[[thermostat]]\nplugin = "
                             "\"drift-removal\"",
                             50));
  both.run();
  double a = 0;
  const Vec<3> pb = momentum(both.p(), nullptr, &a);
  for (int k = 0; k < 3; ++k) CHECK(std::abs(pb[k]) < 1e-13 * a);
}
