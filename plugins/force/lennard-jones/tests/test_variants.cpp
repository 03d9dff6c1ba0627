// The three LJ variants against their closed forms (Allen & Tildesley 2nd ed. sec. 5.2.3;
// Toxvaerd & Dyre 2011): one pair at distance r, energy and force from the plugin.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
double u_lj(double r) { return 4.0 * (std::pow(r, -12) - std::pow(r, -6)); }
double f_lj(double r) { return 24.0 * (2.0 * std::pow(r, -13) - std::pow(r, -7)); }

struct UF {
  double u, f;
};
UF pair(const std::string& variant, double r, double rc = 2.5) {
  const std::string scene = fmt::format(R"(
[box]
lengths = [20.0, 20.0, 20.0]
[[init]]
plugin = "random"
count = 2
[neighbours]
plugin = "brute-force"
[[force]]
plugin = "lennard-jones"
cutoff = {}
variant = "{}"
[run]
steps = 0
)",
                                        rc, variant);
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  auto& P = sim.particles();
  P.x[0] = {5.0, 5.0, 5.0};
  P.x[1] = {5.0 + r, 5.0, 5.0};
  const ForceResult res = sim.evaluate(true, true);
  return {res.energy, -P.f[0][0]};  // force on particle 1 along +x = -force on 0
}
}  // namespace

TEST_CASE("LJ variants: closed forms and continuity at r_c") {
  const double rc = 2.5;
  for (double r : {0.95, 1.12, 1.5, 2.0, 2.45}) {
    const UF t = pair("truncated", r), s = pair("shifted", r), fs = pair("force-shifted", r);
    CHECK(t.u == doctest::Approx(u_lj(r)).epsilon(1e-12));
    CHECK(t.f == doctest::Approx(f_lj(r)).epsilon(1e-12));
    CHECK(s.u == doctest::Approx(u_lj(r) - u_lj(rc)).epsilon(1e-12));
    CHECK(s.f == doctest::Approx(f_lj(r)).epsilon(1e-12));
    CHECK(fs.u == doctest::Approx(u_lj(r) - u_lj(rc) + (r - rc) * f_lj(rc)).epsilon(1e-12));
    CHECK(fs.f == doctest::Approx(f_lj(r) - f_lj(rc)).epsilon(1e-12));
    // F = -dU/dr (central difference)
    const double h = 1e-5;
    const double dudr = (pair("force-shifted", r + h).u - pair("force-shifted", r - h).u) / (2 * h);
    CHECK(fs.f == doctest::Approx(-dudr).epsilon(1e-6));
  }
  const UF edge = pair("force-shifted", rc - 1e-9);
  CHECK(std::abs(edge.u) < 1e-9);
  CHECK(std::abs(edge.f) < 1e-8);
  CHECK(std::abs(pair("shifted", rc - 1e-9).u) < 1e-9);
  CHECK(pair("truncated", rc + 1e-9).u == 0.0);
}

TEST_CASE("LJ variants: the removed key shift and tail corrections with a modified potential are refused") {
  const std::string base = R"(
[box]
lengths = [20.0, 20.0, 20.0]
[[init]]
plugin = "random"
count = 2
[neighbours]
plugin = "brute-force"
[[force]]
plugin = "lennard-jones"
[run]
steps = 0
)";
  CHECK_THROWS_WITH_AS(Simulation<3>(test::scene_from(base, {"force.shift=true"})),
                       doctest::Contains("'shift' is no longer accepted: write variant = \"shifted\""), SceneError);
  for (const char* variant : {"shifted", "force-shifted"})
    CHECK_THROWS_WITH_AS(Simulation<3>(test::scene_from(
                             base, {fmt::format("force.variant=\"{}\"", variant), "force.tail_correction=true"})),
                         doctest::Contains("'tail_correction': tail corrections need variant = \"truncated\""),
                         SceneError);
  CHECK_NOTHROW(Simulation<3>(test::scene_from(base, {"force.variant=\"shifted\""})));
  CHECK_NOTHROW(Simulation<3>(test::scene_from(base, {"force.tail_correction=true"})));
}
