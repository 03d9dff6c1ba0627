// Radii for polydispersity: the radii initializer and the packers' distribution keys.
// References: mean and variance of the requested law (uniform [1-w, 1+w]: variance w^2/3; normal;
// normal truncated at 0: Johnson, Kotz & Balakrishnan, Continuous Univariate Distributions 1,
// ch. 13: mean mu + sigma lambda, variance sigma^2 (1 + alpha lambda - lambda^2), alpha = -mu/sigma,
// lambda = phi(alpha) / (1 - Phi(alpha)); bidisperse: exact count, two radii, R_s (1 - f + f r) = 1)
// within 5 standard errors (N = 108000, fixed seed).
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

// ------------------------------------------------------------------------------------------------
// radii
// ------------------------------------------------------------------------------------------------
namespace {
std::string radii_scene(const std::string& keys, int seed = 4) {
  return fmt::format(R"(
[system]
seed = {}
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [30, 30, 30]
spacing = 2.0
mass = 2.0
[[init]]
plugin = "radii"
{}
[run]
steps = 0
)",
                     seed, keys);
}
}  // namespace

TEST_CASE("radii: uniform and gaussian statistics, N = 108000") {
  {
    Loaded<3> l(radii_scene("distribution = \"uniform\"\nwidth = 0.2"));
    const auto& R = l.p().field("radius");
    check_moments(R, 1.0, 0.04 / 3.0, "uniform width 0.2");
    CHECK(*std::min_element(R.begin(), R.end()) >= 0.8);
    CHECK(*std::max_element(R.begin(), R.end()) <= 1.2);
    for (double im : l.p().inv_mass) CHECK(im == 1.0);  // mass = "unit" (the lattice's 2.0 is replaced)
  }
  {
    Loaded<3> l(radii_scene("distribution = \"gaussian\"\nwidth = 0.1\nmean_radius = 0.5"));
    check_moments(l.p().field("radius"), 0.5, 0.05 * 0.05, "gaussian width 0.1, mean_radius 0.5");
  }
  {  // width 0.5: the truncation at R > 0 matters (2.3 % of the normal is below 0)
    Loaded<3> l(radii_scene("distribution = \"gaussian\"\nwidth = 0.5"));
    const auto& R = l.p().field("radius");
    CHECK(*std::min_element(R.begin(), R.end()) > 0.0);
    const double alpha = -2.0, phi = std::exp(-0.5 * alpha * alpha) / std::sqrt(2 * kPi);
    const double Z = 0.5 * std::erfc(alpha / std::sqrt(2.0)), lam = phi / Z;
    check_moments(R, 1.0 + 0.5 * lam, 0.25 * (1 + alpha * lam - lam * lam), "gaussian width 0.5, truncated");
  }
}

TEST_CASE("radii: bidisperse count, ratio and mean; volume masses; normalize; keep; seeds") {
  {
    Loaded<3> l(radii_scene("distribution = \"bidisperse\"\nratio = 1.4\nfraction = 0.3\nmass = \"volume\""));
    const auto& R = l.p().field("radius");
    const double rs = 1.0 / (1.0 - 0.3 + 0.3 * 1.4);
    std::size_t large = 0;
    for (double r : R) {
      const bool is_large = std::abs(r - 1.4 * rs) < 1e-12;
      CHECK((is_large || std::abs(r - rs) < 1e-12));
      large += is_large;
    }
    CHECK(large == 32400);  // round(0.3 * 108000)
    const Moments m = moments(R);
    CHECK(m.mean == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(m.var == doctest::Approx(rs * rs * 0.3 * 0.7 * 0.16 * 108000.0 / 107999.0).epsilon(1e-9));
    for (std::size_t i = 0; i < R.size(); ++i) CHECK(l.p().inv_mass[i] * R[i] * R[i] * R[i] == doctest::Approx(1.0));
    // the large ones are spread over the lattice, not a block: both halves hold about 30 %
    std::size_t first = 0;
    for (std::size_t i = 0; i < R.size() / 2; ++i) first += R[i] > 1.0;
    CHECK(std::abs(double(first) / double(R.size() / 2) - 0.3) < 0.01);
  }
  {
    Loaded<3> l(radii_scene("distribution = \"uniform\"\nwidth = 0.5\nnormalize = true\nmass = \"keep\""));
    CHECK(moments(l.p().field("radius")).mean == doctest::Approx(1.0).epsilon(1e-13));
    for (double im : l.p().inv_mass) CHECK(im == 0.5);
  }
  {  // 2D volume masses: m = R^2
    Loaded<2> l(R"(
[system]
dimension = 2
[[init]]
plugin = "lattice"
lattice = "square"
cells = [100, 100]
spacing = 3.0
[[init]]
plugin = "radii"
distribution = "gaussian"
width = 0.2
mass = "volume"
[run]
steps = 0
)");
    const auto& R = l.p().field("radius");
    for (std::size_t i = 0; i < R.size(); ++i) CHECK(l.p().inv_mass[i] * R[i] * R[i] == doctest::Approx(1.0));
    check_moments(R, 1.0, 0.04, "2D gaussian width 0.2");
  }
  {
    Loaded<3> a(radii_scene("distribution = \"uniform\"\nwidth = 0.2", 4));
    Loaded<3> b(radii_scene("distribution = \"uniform\"\nwidth = 0.2", 4));
    Loaded<3> c(radii_scene("distribution = \"uniform\"\nwidth = 0.2", 5));
    CHECK(a.p().field("radius") == b.p().field("radius"));
    CHECK(a.p().field("radius") != c.p().field("radius"));
  }
}

TEST_CASE("radii: bad combinations are errors") {
  CHECK_THROWS_AS(Loaded<3>(radii_scene("distribution = \"uniform\"")), SceneError);  // no width
  CHECK_THROWS_AS(Loaded<3>(radii_scene("distribution = \"uniform\"\nwidth = 1.2")), SceneError);
  CHECK_THROWS_AS(Loaded<3>(radii_scene("distribution = \"gaussian\"\nwidth = 0.1\nratio = 2.0")), SceneError);
  CHECK_THROWS_AS(Loaded<3>(radii_scene("distribution = \"bidisperse\"")), SceneError);  // no ratio
  CHECK_THROWS_AS(Loaded<3>(radii_scene("distribution = \"monodisperse\"\nfraction = 0.2")), SceneError);
  CHECK_THROWS(Loaded<3>("[box]\nlengths = [4.0, 4.0, 4.0]\n[[init]]\nplugin = \"radii\"\n[run]\nsteps = 0\n"));
}

TEST_CASE("packers: lubachevsky-stillinger and soft-compress accept the distribution keys") {
  {
    Loaded<3> l(R"(
[system]
seed = 2
[[init]]
plugin = "lubachevsky-stillinger"
count = 300
packing_fraction = 0.5
distribution = "bidisperse"
ratio = 1.4
fraction = 0.3
masses = "volume"
quiet = true
[run]
steps = 0
)");
    const auto& R = l.p().field("radius");
    std::map<double, int> n;
    for (double r : R) ++n[std::round(r * 1e9) / 1e9];
    REQUIRE(n.size() == 2);
    CHECK(n.rbegin()->second == 90);
    CHECK(n.rbegin()->first / n.begin()->first == doctest::Approx(1.4).epsilon(1e-8));
    CHECK(moments(R).mean == doctest::Approx(1.0).epsilon(1e-12));
    for (std::size_t i = 0; i < R.size(); ++i) CHECK(l.p().inv_mass[i] * R[i] * R[i] * R[i] == doctest::Approx(1.0));
  }
  {
    Loaded<3> l(R"(
[system]
seed = 2
[[init]]
plugin = "lubachevsky-stillinger"
count = 400
packing_fraction = 0.5
distribution = "gaussian"
width = 0.1
mean_radius = 2.0
quiet = true
[run]
steps = 0
)");
    const Moments m = moments(l.p().field("radius"));
    CHECK(m.mean == doctest::Approx(2.0).epsilon(1e-12));  // normalised to mean_radius
    // standard deviation 0.2 within 5 standard errors (sd / sqrt(2 N) = 0.007)
    CHECK(std::abs(std::sqrt(m.var) - 0.2) < 0.035);
  }
  {
    Loaded<2> l(R"(
[system]
dimension = 2
seed = 3
[[init]]
plugin = "soft-compress"
count = 200
packing_fraction = 0.6
growth_step = 0.02
distribution = "uniform"
width = 0.2
quiet = true
[run]
steps = 0
)");
    const auto& R = l.p().field("radius");
    CHECK(moments(R).mean == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(*std::min_element(R.begin(), R.end()) > 0.75);
    CHECK(*std::max_element(R.begin(), R.end()) < 1.25);
    CHECK(std::set<double>(R.begin(), R.end()).size() > 150);  // continuous, not species
  }
  const char* both = "[[init]]\nplugin = \"lubachevsky-stillinger\"\ncount = 100\nradii = [1.0, 2.0]\n"
                     "distribution = \"uniform\"\nwidth = 0.1\n[run]\nsteps = 0\n";
  CHECK_THROWS_AS(Loaded<3>(both, false), SceneError);
  const char* stray = "[[init]]\nplugin = \"soft-compress\"\ncount = 100\npacking_fraction = 0.3\nratio = 2.0\n"
                      "[run]\nsteps = 0\n";
  CHECK_THROWS_AS(Loaded<3>(stray, false), SceneError);
}

