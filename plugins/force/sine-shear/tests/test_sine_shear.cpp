// The sine-shear force (docs/granular-observables.md): the formula F_axis = f0 sin(2 pi x_g / L_g
// + phase) evaluated here, and its sign at x = L/4 (+f0) and 3L/4 (-f0), also for unwrapped
// positions (x + L, x - L).
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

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
