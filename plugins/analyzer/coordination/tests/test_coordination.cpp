// The coordination analyzer (docs/granular-observables.md): fcc of touching spheres 12 (18 with
// the second shell), square lattice 4 (8), touching discs on the triangular lattice 6, and an
// independent all-pairs count for random polydisperse configurations.
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

namespace {
template <int D>
std::pair<double, double> coordination(const std::string& toml) {
  Loaded<D> l(toml);
  l.run();
  return {l.last("coordination_number"), l.last("rattler_fraction")};
}
std::string lattice_scene(const char* lattice, const char* cells, const std::string& analyzer, int dim = 3,
                          const std::string& extra_init = "") {
  return fmt::format(R"(
[system]
dimension = {}
[[init]]
plugin = "lattice"
lattice = "{}"
cells = {}
spacing = 1.0
{}
[[analyzer]]
plugin = "coordination"
every = 1
{}
[run]
steps = 0
)",
                     dim, lattice, cells, extra_init, analyzer);
}

// all pairs, exact minimum image: mean number of neighbours with r < contact (R_i + R_j)
template <int D>
double brute_coordination(const Particles<D>& P, const Box<D>& box, double contact) {
  const auto& R = P.field("radius");
  std::size_t c = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    for (std::size_t j = i + 1; j < P.size(); ++j) {
      const Vec<D> d = box.displacement_exact(P.x[i], P.x[j]);
      const double s = contact * (R[i] + R[j]);
      c += dot<D>(d, d) < s * s;
    }
  return 2.0 * double(c) / double(P.size());
}
}  // namespace

TEST_CASE("coordination: fcc touching spheres 12, square lattice 4, shells and rattlers") {
  const double rf = 1.0 / (2.0 * std::sqrt(2.0));  // fcc nearest-neighbour distance a / sqrt(2)
  auto fcc = [&](double radius, const std::string& more = "") {
    return coordination<3>(lattice_scene("fcc", "[4, 4, 4]", fmt::format("radius = {:.17g}\n{}", radius, more)));
  };
  CHECK(fcc(rf) == std::pair<double, double>{12.0, 0.0});
  // 2 x 2 x 2 cells: L = 2, two grid cells per axis (the stencil's -1 and +1 are one cell)
  CHECK(coordination<3>(lattice_scene("fcc", "[2, 2, 2]", fmt::format("radius = {:.17g}", rf))) ==
        std::pair<double, double>{12.0, 0.0});
  CHECK(fcc(rf * 0.999) == std::pair<double, double>{0.0, 1.0});  // not touching: all rattlers
  CHECK(fcc(rf, "contact = 1.2").first == 12.0);                     // second shell at a = 1 > 1.2 * 2 R
  CHECK(fcc(rf, "contact = 1.5").first == 18.0);                     // 12 + 6 at distance a
  // the radius field (radii initializer) instead of the parameter
  CHECK(coordination<3>(lattice_scene("fcc", "[3, 3, 3]", "", 3,
                                      fmt::format("[[init]]\nplugin = \"radii\"\nmean_radius = {:.17g}", rf))) ==
        std::pair<double, double>{12.0, 0.0});
  auto sq = [&](const std::string& more) {
    return coordination<2>(lattice_scene("square", "[10, 10]", "radius = 0.5\n" + more, 2));
  };
  CHECK(sq("") == std::pair<double, double>{4.0, 0.0});
  CHECK(sq("contact = 1.5").first == 8.0);  // diagonal neighbours at sqrt(2) < 1.5
  CHECK(sq("contact = 0.99") == std::pair<double, double>{0.0, 1.0});
  // triangular (hexagonal) packing of touching discs: 6
  CHECK(coordination<2>(lattice_scene("hexagonal", "[6, 4]", "radius = 0.5", 2)) == std::pair<double, double>{6.0, 0.0});
}

TEST_CASE("coordination: random polydisperse configurations against an all-pairs count") {
  // dense (3000) and dilute (60: the grid is coarsened to about 2N cells)
  for (const auto& [periodic, count] : {std::pair{"true", 3000}, std::pair{"[true, false, true]", 3000},
                                        std::pair{"false", 3000}, std::pair{"true", 60}, std::pair{"false", 60}}) {
    Loaded<3> l(fmt::format(R"(
[system]
seed = 31
[box]
lengths = [16.0, 16.0, 16.0]
periodic = {}
[[init]]
plugin = "random"
count = {}
[[init]]
plugin = "radii"
distribution = "uniform"
width = 0.3
mean_radius = 0.6
[[analyzer]]
plugin = "coordination"
every = 1
contact = 1.1
[run]
steps = 0
)",
                            periodic, count));
    l.run();
    const double ref = brute_coordination<3>(l.p(), l.box(), 1.1);
    INFO("periodic = " << periodic << ", N = " << count << ", all-pairs " << ref);
    CHECK(ref > (count > 100 ? 1.0 : 0.0));
    CHECK(l.last("coordination_number") == doctest::Approx(ref).epsilon(1e-12));
  }
  Loaded<2> l(R"(
[system]
dimension = 2
seed = 32
[box]
lengths = [40.0, 40.0]
[[init]]
plugin = "random"
count = 3000
[[init]]
plugin = "radii"
distribution = "bidisperse"
ratio = 1.4
mean_radius = 0.5
[[analyzer]]
plugin = "coordination"
every = 1
[run]
steps = 0
)");
  l.run();
  const double ref = brute_coordination<2>(l.p(), l.box(), 1.0 + 1e-9);
  CHECK(ref > 1.0);
  CHECK(l.last("coordination_number") == doctest::Approx(ref).epsilon(1e-12));
}
