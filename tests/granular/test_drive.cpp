// Driving and drift: the sine-shear force and the drift-removal thermostat (docs/granular-observables.md).
//  - sine-shear: the formula F_axis = f0 sin(2 pi x_g / L_g + phase) evaluated here, and its sign
//    at x = L/4 (+f0) and 3L/4 (-f0), also for unwrapped positions (x + L, x - L);
//  - drift-removal: total momentum 0 afterwards, relative velocities unchanged, the removed
//    kinetic energy M |V|^2 / 2.
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

// ------------------------------------------------------------------------------------------------
// sine-shear
// ------------------------------------------------------------------------------------------------
TEST_CASE("sine-shear: F_axis = f0 sin(2 pi x / L + phase), other components and energy zero") {
  Loaded<3> l(R"(
[system]
seed = 3
[box]
lengths = [10.0, 8.0, 6.0]
[[init]]
plugin = "random"
count = 64
[[force]]
plugin = "sine-shear"
f0 = 0.7
phase = 0.3
[run]
steps = 0
)");
  const ForceResult r = l.sim->evaluate(true, true);
  CHECK(r.energy == 0.0);
  CHECK(r.virial == 0.0);
  for (std::size_t i = 0; i < l.p().size(); ++i) {
    const auto& x = l.p().x[i];
    const auto& f = l.p().f[i];
    CHECK(f[0] == 0.0);
    CHECK(f[1] == 0.0);
    CHECK(f[2] == doctest::Approx(0.7 * std::sin(2 * kPi * x[0] / 10.0 + 0.3)).epsilon(1e-13));
  }
}

TEST_CASE("sine-shear: sign and axis at known points, unwrapped positions, 2D default axis") {
  {
    Loaded<3> l(R"(
[box]
lengths = [10.0, 8.0, 6.0]
[[init]]
plugin = "random"
count = 6
[[force]]
plugin = "sine-shear"
f0 = 0.5
[run]
steps = 0
)");
    // x = L/4, 3L/4, 0, L/4 + L (unwrapped), L/4 - L, L/2
    const double xs[] = {2.5, 7.5, 0.0, 12.5, -7.5, 5.0};
    const double want[] = {0.5, -0.5, 0.0, 0.5, 0.5, 0.0};
    for (int i = 0; i < 6; ++i) l.p().x[i] = {xs[i], 1.0 + i, 2.0};
    l.sim->evaluate(false, false);
    for (int i = 0; i < 6; ++i) {
      INFO("x = " << xs[i]);
      CHECK(l.p().f[i][2] == doctest::Approx(want[i]).epsilon(1e-12).scale(1));
      CHECK(l.p().f[i][0] == 0.0);
      CHECK(l.p().f[i][1] == 0.0);
    }
  }
  {  // another pair of axes: force along x, varying along y
    Loaded<3> l(R"(
[box]
lengths = [10.0, 8.0, 6.0]
[[init]]
plugin = "random"
count = 2
[[force]]
plugin = "sine-shear"
f0 = 2.0
axis = "x"
gradient = "y"
[run]
steps = 0
)");
    l.p().x[0] = {1.0, 2.0, 3.0};  // y = L_y / 4
    l.p().x[1] = {1.0, 6.0, 3.0};  // y = 3 L_y / 4
    l.sim->evaluate(false, false);
    CHECK(l.p().f[0][0] == doctest::Approx(2.0).epsilon(1e-12));
    CHECK(l.p().f[1][0] == doctest::Approx(-2.0).epsilon(1e-12));
    CHECK(l.p().f[0][1] == 0.0);
    CHECK(l.p().f[0][2] == 0.0);
  }
  {  // 2D: the default force axis is y
    Loaded<2> l(R"(
[system]
dimension = 2
[box]
lengths = [12.0, 5.0]
[[init]]
plugin = "random"
count = 2
[[force]]
plugin = "sine-shear"
f0 = -0.25
[run]
steps = 0
)");
    l.p().x[0] = {3.0, 1.0};
    l.p().x[1] = {10.0, 1.0};
    l.sim->evaluate(false, false);
    CHECK(l.p().f[0][1] == doctest::Approx(-0.25).epsilon(1e-12));
    CHECK(l.p().f[1][1] == doctest::Approx(-0.25 * std::sin(2 * kPi * 10.0 / 12.0)).epsilon(1e-12));
    CHECK(l.p().f[0][0] == 0.0);
  }
}

TEST_CASE("sine-shear: axis == gradient, a non-periodic gradient axis and z in 2D are errors") {
  const std::string base = R"(
[box]
lengths = [10.0, 8.0, 6.0]
periodic = {}
[[init]]
plugin = "random"
count = 4
[[force]]
plugin = "sine-shear"
f0 = 1.0
{}
[run]
steps = 0
)";
  CHECK_THROWS_AS(Loaded<3>(fmt::format(fmt::runtime(base), "true", "axis = \"x\"\ngradient = \"x\"")), SceneError);
  CHECK_THROWS_AS(Loaded<3>(fmt::format(fmt::runtime(base), "[false, true, true]", "")), SceneError);
  CHECK_NOTHROW(Loaded<3>(fmt::format(fmt::runtime(base), "[true, true, false]", "")));  // the force axis need not be periodic
  CHECK_THROWS_AS(Loaded<2>("[system]\ndimension = 2\n[box]\nlengths = [4.0, 4.0]\n[[init]]\nplugin = \"random\"\n"
                            "count = 2\n[[force]]\nplugin = \"sine-shear\"\nf0 = 1.0\naxis = \"z\"\n[run]\nsteps = 0\n"),
                  SceneError);
}

// ------------------------------------------------------------------------------------------------
// drift-removal
// ------------------------------------------------------------------------------------------------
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

