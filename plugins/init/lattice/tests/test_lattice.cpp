// lattice: vacancies reach the density, the sites are a random subset of the lattice, and a count
// that contradicts the density is an error.
#include <set>

#include "packing_helpers.hpp"

using namespace modmd;
using namespace packing_test;

TEST_CASE("lattice: vacancies reach the density, sites are a random subset") {
  auto load = [](std::uint64_t seed) {
    return std::make_unique<Loaded<3>>(fmt::format(R"([system]
seed = {}
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [6, 6, 6]
count = 600
density = 0.3
[run]
steps = 0
)",
                                                   seed));
  };
  auto a = load(1), b = load(1), c = load(2);
  REQUIRE(a->p().size() == 600);
  CHECK(600.0 / a->box().volume() == doctest::Approx(0.3));
  // every particle on an fcc site of the full lattice (a = L / 6), no site twice
  const double a0 = a->box().length(0) / 6;
  std::set<std::array<long, 3>> sites;
  for (auto& x : a->p().x) {
    std::array<long, 3> s;
    for (int k = 0; k < 3; ++k) {
      const double u = x[k] / (0.5 * a0);
      s[k] = std::lround(u);
      CHECK(std::abs(u - static_cast<double>(s[k])) < 1e-9);
    }
    CHECK((s[0] + s[1] + s[2]) % 2 == 0);  // fcc: half-integer coordinates sum to an integer
    sites.insert(s);
  }
  CHECK(sites.size() == 600);
  CHECK(a->p().x == b->p().x);
  CHECK(a->p().x != c->p().x);
  CHECK_THROWS_AS(Loaded<3>("[[init]]\nplugin = \"lattice\"\nlattice = \"fcc\"\ncells = [2, 2, 2]\ncount = 33\n"
                            "density = 0.3\n[run]\nsteps = 0\n"),
                  SceneError);
}
