// The packing analyzer: fcc and hexagonal reference values, rattlers in an fcc octahedral hole,
// and a jammed lubachevsky-stillinger packing (amorphous, close to isostatic). Runs in a scratch
// working directory (the input files it writes).
#include <fstream>

#include "packing_helpers.hpp"

using namespace modmd;
using namespace packing_test;

namespace {
std::map<std::string, double> analyze(const std::string& xyz_name, const std::string& xyz, int dim,
                                      const std::string& extra = "") {
  {
    std::ofstream out(xyz_name);
    out << xyz;
  }
  const std::string toml = fmt::format(R"([system]
dimension = {}
[[init]]
plugin = "from-file"
path = "{}"
[[analyzer]]
plugin = "packing"
every = 1
{}
[run]
steps = 0
)",
                                       dim, xyz_name, extra);
  const Scene sc = load_scene_text(toml, "<test scene>", {}, "");
  std::map<std::string, double> m;
  RunOptions o;
  o.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) { m[name] = v; };
  run_scene(sc, o);
  return m;
}
}  // namespace

TEST_CASE("packing analyzer: fcc and hexagonal reference values") {
  // fcc of touching unit spheres: phi = pi / (3 sqrt 2), 12 contacts, Q6 = 0.57452
  const int nc = 4;
  const double a = 2 * std::sqrt(2.0);
  std::string xyz = fmt::format("{}\nLattice=\"{} 0 0 0 {} 0 0 0 {}\" Properties=species:S:1:pos:R:3:radius:R:1\n",
                                4 * nc * nc * nc, nc * a, nc * a, nc * a);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < nc; ++i)
    for (int j = 0; j < nc; ++j)
      for (int k = 0; k < nc; ++k)
        for (auto& b : basis)
          xyz += fmt::format("A {} {} {} 1.0\n", (i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a);
  auto m = analyze("fcc.xyz", xyz, 3);
  CHECK(m.at("packing_fraction") == doctest::Approx(M_PI / (3 * std::sqrt(2.0))));
  CHECK(m.at("contact_number") == doctest::Approx(12));
  CHECK(m.at("contact_number_nr") == doctest::Approx(12));
  CHECK(m.at("rattler_fraction") == doctest::Approx(0));
  CHECK(m.at("q6_global") == doctest::Approx(0.57452).epsilon(1e-4));
  CHECK(m.at("q6_local") == doctest::Approx(0.57452).epsilon(1e-4));
  CHECK(m.at("crystalline_fraction") == doctest::Approx(1));
  CHECK(m.at("min_gap") == doctest::Approx(0).epsilon(1e-9));
  // hexagonal discs: phi = pi / (2 sqrt 3), 6 contacts, psi6 = 1
  const int nx = 8, ny = 8;  // rectangular cell 2 x 2 sqrt 3 with two discs
  const double h = 2 * std::sqrt(3.0);
  std::string x2 = fmt::format("{}\nLattice=\"{} 0 0 {}\" Properties=species:S:1:pos:R:2:radius:R:1\n", 2 * nx * ny,
                               2.0 * nx, h * ny);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      x2 += fmt::format("A {} {} 1.0\n", 2.0 * i, h * j);
      x2 += fmt::format("A {} {} 1.0\n", 2.0 * i + 1.0, h * j + 0.5 * h);
    }
  auto m2 = analyze("hex.xyz", x2, 2);
  CHECK(m2.at("packing_fraction") == doctest::Approx(M_PI / (2 * std::sqrt(3.0))));
  CHECK(m2.at("contact_number") == doctest::Approx(6));
  CHECK(m2.at("q6_global") == doctest::Approx(1.0));
  CHECK(m2.at("crystalline_fraction") == doctest::Approx(1));
}

// Rattler removal on a constructed case: fcc of touching unit spheres (cube cell a = 2 sqrt 2)
// with one extra sphere in the octahedral hole at the cell centre, whose six neighbours are at
// a / 2 = sqrt 2. Radius 0.3: no contact, a rattler (the fcc spheres keep 12). Radius
// sqrt 2 - 1: touches all six, 6 >= D + 1 contacts, not a rattler.
TEST_CASE("packing analyzer: rattlers in an fcc octahedral hole") {
  const int nc = 4;
  const double a = 2 * std::sqrt(2.0);
  auto build = [&](double r_hole) {
    std::string xyz = fmt::format("{}\nLattice=\"{} 0 0 0 {} 0 0 0 {}\" Properties=species:S:1:pos:R:3:radius:R:1\n",
                                  4 * nc * nc * nc + 1, nc * a, nc * a, nc * a);
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    for (int i = 0; i < nc; ++i)
      for (int j = 0; j < nc; ++j)
        for (int k = 0; k < nc; ++k)
          for (auto& b : basis)
            xyz += fmt::format("A {:.17g} {:.17g} {:.17g} 1.0\n", (i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a);
    xyz += fmt::format("B {:.17g} {:.17g} {:.17g} {:.17g}\n", 1.5 * a, 1.5 * a, 1.5 * a, r_hole);
    return xyz;
  };
  const double n = 4 * nc * nc * nc + 1;
  auto m = analyze("fcc-rattler.xyz", build(0.3), 3);
  CHECK(m.at("contact_number") == doctest::Approx(12 * (n - 1) / n));
  CHECK(m.at("contact_number_nr") == doctest::Approx(12));
  CHECK(m.at("rattler_fraction") == doctest::Approx(1 / n));
  auto t = analyze("fcc-filled.xyz", build(std::sqrt(2.0) - 1), 3);
  CHECK(t.at("contact_number") == doctest::Approx((12 * (n - 1) + 12) / n));
  CHECK(t.at("contact_number_nr") == doctest::Approx((12 * (n - 1) + 12) / n));
  CHECK(t.at("rattler_fraction") == doctest::Approx(0));
}

TEST_CASE("packing analyzer on an LS packing: jammed contact network, amorphous") {
  const Scene sc = load_scene_text(ls_scene(3, 1000, "growth_rate = 0.03") +
                                       "[[analyzer]]\nplugin = \"packing\"\nevery = 1\ncontact_tolerance = 1e-6\n",
                                   "<test scene>", {}, "");
  std::map<std::string, double> m;
  RunOptions o;
  o.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) { m[name] = v; };
  run_scene(sc, o);
  CHECK(m.at("min_gap") >= -1e-10);
  // jammed amorphous packing: close to 2D contacts per non-rattler (isostatic = 6); measured 5.5
  // at this tolerance (docs/packing.md), far from the 12 of a crystal and from the ~0 of a gas
  CHECK(m.at("contact_number_nr") > 5.0);
  CHECK(m.at("contact_number_nr") < 6.5);
  CHECK(m.at("rattler_fraction") < 0.2);
  CHECK(m.at("q6_global") < 0.1);
  CHECK(m.at("crystalline_fraction") < 0.1);
}
