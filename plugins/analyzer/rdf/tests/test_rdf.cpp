// g(r) of the LJ liquid near the triple point, rho = 0.8442, T = 0.722 (the textbook state of
// Verlet, Phys. Rev. 159, 98 (1967) and Phys. Rev. 165, 201 (1968), used e.g. in Frenkel & Smit's
// and Allen & Tildesley's g(r) figures). Published first peak: position r = 1.09 - 1.11 sigma,
// height about 3.0 (Verlet 1968's g(r) at rho = 0.844, T = 0.722 peaks near 3.05). The test allows
// r_peak = 1.10 +- 0.03 and g_peak = 3.0 +- 0.2 (the bin width and the spread of the published
// values). Also: an ideal gas (no forces) gives g = 1 within its noise (shell normalisation), 2D too.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>

#include "scene_helpers.hpp"

using namespace modmd;

TEST_CASE("rdf: LJ liquid near the triple point, first peak") {
  const std::string scene = R"(
[system]
seed = 7
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [6, 6, 6]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 0.722
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
variant = "shifted"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[thermostat]
plugin = "langevin"
temperature = 0.722
friction = 1.0
[[analyzer]]
plugin = "rdf"
every = 50
start = 4000
[[analyzer]]
plugin = "thermo"
every = 100
[run]
steps = 10000
)";
  // The lattice melts during the first 4000 steps; g(r) is averaged over the last 6000.
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  const RunSummary s = sim.run();
  const double pos = s.last.at("rdf_peak_position"), h = s.last.at("rdf_peak_height");
  MESSAGE(fmt::format("first peak of g(r): r = {:.4f}, g = {:.4f}, T = {:.4f}", pos, h, s.averages.at("temperature").mean));
  CHECK(pos == doctest::Approx(1.10).epsilon(0.03 / 1.10));
  CHECK(h == doctest::Approx(3.0).epsilon(0.2 / 3.0));
}

TEST_CASE("rdf: ideal gas gives g = 1 (3D and 2D)") {
  for (int dim : {3, 2}) {
    const std::string scene = fmt::format(R"(
[system]
dimension = {}
seed = 3
[box]
lengths = {}
[[init]]
plugin = "random"
count = {}
[[analyzer]]
plugin = "rdf"
bins = 20
every = 1
[integrator]
plugin = "velocity-verlet"
dt = 0.01
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[run]
steps = 50
)",
                                          dim, dim == 3 ? "[10.0, 10.0, 10.0]" : "[30.0, 30.0]", dim == 3 ? 1000 : 1000);
    RunSummary s;
    if (dim == 3) {
      Simulation<3> sim(test::scene_from(scene));
      sim.initialize();
      s = sim.run();
    } else {
      Simulation<2> sim(test::scene_from(scene));
      sim.initialize();
      s = sim.run();
    }
    MESSAGE(fmt::format("{}D ideal gas: peak g = {:.4f}", dim, s.last.at("rdf_peak_height")));
    CHECK(s.last.at("rdf_peak_height") < 1.1);  // every shell near 1; the largest is 1 + noise
  }
}
