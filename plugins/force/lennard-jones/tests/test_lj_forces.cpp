// Lennard-Jones energy, forces and virial against an independent O(N^2) pair sum (tests/support/lj_reference.hpp)
// from the textbook formulas (long double, exact minimum image), for shift on and off, 2D and
// 3D, through both neighbour finders; and steps = 0 sampling through the thermo analyzer.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "lj_reference.hpp"
#include "scene_helpers.hpp"

using namespace modmd;

namespace {

template <int D>
void check_config(const std::string& finder, bool shift, double density) {
  const std::string scene = fmt::format(R"(
[system]
dimension = {}
seed = 7
[[init]]
plugin = "random"
count = 600
density = {}
[neighbours]
plugin = "{}"
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
variant = "{}"
[[analyzer]]
plugin = "thermo"
every = 1
[run]
steps = 0
)",
                                        D, density, finder, shift ? "shifted" : "truncated");
  Simulation<D> sim(test::scene_from(scene));
  sim.initialize();
  const auto ref = test::lj_reference<D>(sim.particles(), sim.box(), 2.5, shift);
  const RunSummary s = sim.run();  // steps = 0: forces and samples at the initial state
  const auto& p = sim.particles();
  const double n = static_cast<double>(p.size());
  CAPTURE(finder);
  CAPTURE(shift);
  CHECK(s.last.at("potential_energy") == doctest::Approx(double(ref.energy / n)).epsilon(1e-12));
  // no velocities were set: pressure = W / (D V)
  CHECK(s.last.at("pressure") == doctest::Approx(double(ref.virial / (D * sim.box().volume()))).epsilon(1e-12));
  long double fmax = 0, err = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < D; ++k) {
      fmax = std::max(fmax, std::fabs(ref.f[i][k]));
      err = std::max(err, std::fabs(ref.f[i][k] - p.f[i][k]));
    }
  CHECK(fmax > 0);
  CHECK(double(err / fmax) < 1e-12);
  // the direct evaluation API agrees too
  const ForceResult r = sim.evaluate(true, true);
  CHECK(r.energy == doctest::Approx(double(ref.energy)).epsilon(1e-12));
  CHECK(r.virial == doctest::Approx(double(ref.virial)).epsilon(1e-12));
}
}  // namespace

TEST_CASE("LJ energy, forces and virial equal an independent pair sum (3D)") {
  for (const char* finder : {"brute-force", "cell-list"})
    for (bool shift : {false, true}) check_config<3>(finder, shift, 0.3);
}
TEST_CASE("LJ energy, forces and virial equal an independent pair sum (2D)") {
  for (const char* finder : {"brute-force", "cell-list"})
    for (bool shift : {false, true}) check_config<2>(finder, shift, 0.3);
}

TEST_CASE("LJ tail correction matches the closed form (3D)") {
  const std::string base = R"(
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [6, 6, 6]
density = 0.8
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
[run]
steps = 0
)";
  Simulation<3> a(test::scene_from(base));
  a.initialize();
  Simulation<3> b(test::scene_from(base, {"force.tail_correction=true"}));
  b.initialize();
  const ForceResult ra = a.evaluate(true, true), rb = b.evaluate(true, true);
  const double rho = 0.8, n = 864, V = n / rho;
  const double sr3 = std::pow(1 / 2.5, 3), sr9 = sr3 * sr3 * sr3;
  const double e_tail = 8.0 / 3.0 * M_PI * rho * (sr9 / 3 - sr3);          // plugins/force/lennard-jones/README.md
  const double p_tail = 16.0 / 3.0 * M_PI * rho * rho * (2.0 / 3.0 * sr9 - sr3);
  CHECK((rb.energy - ra.energy) / n == doctest::Approx(e_tail).epsilon(1e-12));
  CHECK((rb.virial - ra.virial) / (3 * V) == doctest::Approx(p_tail).epsilon(1e-12));
}
