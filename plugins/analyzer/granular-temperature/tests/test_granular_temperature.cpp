// The granular-temperature analyzer (docs/granular-observables.md): a constructed velocity field
// (uniform flow + Gaussian noise + sine profile) with its analytic expectation, within 5 standard
// errors.
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

namespace {
// mean over the slabs of the variance of A sin(k x), x uniform in each slab (analytic)
double sine_residual(double A, int bins) {
  double s = 0;
  const double w = 2 * kPi / bins;  // in units of k x
  for (int b = 0; b < bins; ++b) {
    const double a = b * w, c = a + w;
    const double m1 = (std::cos(a) - std::cos(c)) / w;
    const double m2 = 0.5 - (std::sin(2 * c) - std::sin(2 * a)) / (4 * w);
    s += m2 - m1 * m1;
  }
  return A * A * s / bins;
}

struct GranResult {
  double local, global;
};
// N particles uniform in a 20 x 10 x 10 box; v = (U + s g, s g, A sin(2 pi x / 20) + s g).
GranResult granular(int bins, const std::string& extra = "", bool masses = false) {
  Loaded<3> l(fmt::format(R"(
[system]
seed = 21
[box]
lengths = [20.0, 10.0, 10.0]
[[init]]
plugin = "random"
count = 100000
[[analyzer]]
plugin = "granular-temperature"
every = 1
bins = {}
{}
[run]
steps = 0
)",
                          bins, extra));
  Rng rng(77);
  auto& P = l.p();
  for (std::size_t i = 0; i < P.size(); ++i) {
    P.v[i] = {1.5 + 0.2 * rng.normal(), 0.2 * rng.normal(), std::sin(2 * kPi * P.x[i][0] / 20.0) + 0.2 * rng.normal()};
    if (masses) P.inv_mass[i] = 1.0 / (0.5 + 1.5 * rng.uniform());
  }
  l.run();
  return {l.last("granular_temperature"), l.last("granular_temperature_global")};
}
}  // namespace

TEST_CASE("granular-temperature: uniform flow + noise + sine profile, N = 100000") {
  const double n = 100000, s2 = 0.04;
  // global: the flow U is removed, the sine profile is not: (1/2)(3 s^2 + A^2 / 2)
  // local (20 slabs): (1/2)(3 s^2 (1 - bins / N) + within-slab variance of the sine)
  const GranResult r20 = granular(20), r40 = granular(40);
  const double g_ref = 0.5 * (3 * s2 + 0.5);
  const double l20 = 0.5 * (3 * s2 * (1 - 20 / n) + sine_residual(1.0, 20));
  const double l40 = 0.5 * (3 * s2 * (1 - 40 / n) + sine_residual(1.0, 40));
  // standard errors per particle: global sqrt(1.5 s^4 + A^4 / 32), local sqrt(1.5 s^4)
  const double se_g = std::sqrt(1.5 * s2 * s2 + 1.0 / 32) / std::sqrt(n), se_l = std::sqrt(1.5 * s2 * s2) / std::sqrt(n);
  MESSAGE(fmt::format("global {:.6f} (reference {:.6f}), local(20) {:.6f} (reference {:.6f}, of which sine residual "
                      "{:.6f}), local(40) {:.6f} (reference {:.6f}), 5 se {:.1e} / {:.1e}",
                      r20.global, g_ref, r20.local, l20, 0.5 * sine_residual(1.0, 20), r40.local, l40, 5 * se_g,
                      5 * se_l));
  CHECK(std::abs(r20.global - g_ref) < 5 * se_g);
  CHECK(r40.global == doctest::Approx(r20.global).epsilon(1e-12));
  CHECK(std::abs(r20.local - l20) < 5 * se_l);
  CHECK(std::abs(r40.local - l40) < 5 * se_l);
  // the same velocities: the difference is the sine residual's (the noise nearly cancels)
  CHECK((r20.local - r40.local) == doctest::Approx(l20 - l40).epsilon(0.05));
  // slabs along y do not see the profile (it varies along x): local ~ global
  const GranResult ry = granular(20, "gradient = \"y\"");
  CHECK(ry.local == doctest::Approx(ry.global * (1 - 20 / n)).epsilon(0.01));
}

TEST_CASE("granular-temperature: mass weighting against the one-pass formula") {
  // (1/(2N)) (sum m v^2 - |sum m v|^2 / M), globally and summed over the slabs
  Loaded<3> l(R"(
[system]
seed = 22
[box]
lengths = [20.0, 10.0, 10.0]
[[init]]
plugin = "random"
count = 5000
[[analyzer]]
plugin = "granular-temperature"
every = 1
bins = 7
weighting = "mass"
[run]
steps = 0
)");
  Rng rng(78);
  auto& P = l.p();
  for (std::size_t i = 0; i < P.size(); ++i) {
    P.v[i] = {1.5 + 0.2 * rng.normal(), 0.3 * rng.normal(), std::sin(2 * kPi * P.x[i][0] / 20.0) + 0.2 * rng.normal()};
    P.inv_mass[i] = 1.0 / (0.5 + 1.5 * rng.uniform());
  }
  std::vector<double> M(8, 0.0), K(8, 0.0);
  std::vector<Vec<3>> p(8, Vec<3>{});
  for (std::size_t i = 0; i < P.size(); ++i) {
    const double m = 1.0 / P.inv_mass[i];
    for (int b : {7, static_cast<int>(P.x[i][0] / 20.0 * 7)}) {  // slot 7: everything
      M[b] += m;
      K[b] += m * dot<3>(P.v[i], P.v[i]);
      for (int k = 0; k < 3; ++k) p[b][k] += m * P.v[i][k];
    }
  }
  double local = 0;
  for (int b = 0; b < 7; ++b) local += K[b] - dot<3>(p[b], p[b]) / M[b];
  l.run();
  CHECK(l.last("granular_temperature_global") ==
        doctest::Approx(0.5 * (K[7] - dot<3>(p[7], p[7]) / M[7]) / 5000.0).epsilon(1e-10));
  CHECK(l.last("granular_temperature") == doctest::Approx(0.5 * local / 5000.0).epsilon(1e-10));
}

TEST_CASE("granular-temperature: 2D, flow along y varying along x") {
  Loaded<2> l(R"(
[system]
dimension = 2
seed = 23
[box]
lengths = [30.0, 10.0]
[[init]]
plugin = "random"
count = 60000
[[analyzer]]
plugin = "granular-temperature"
every = 1
[run]
steps = 0
)");
  Rng rng(79);
  auto& P = l.p();
  for (std::size_t i = 0; i < P.size(); ++i)
    P.v[i] = {-0.7 + 0.1 * rng.normal(), 2.0 * std::sin(2 * kPi * P.x[i][0] / 30.0) + 0.1 * rng.normal()};
  l.run();
  const double n = 60000, s2 = 0.01;
  const double g_ref = 0.5 * (2 * s2 + 2.0), l_ref = 0.5 * (2 * s2 * (1 - 20 / n) + sine_residual(2.0, 20));
  const double se_g = std::sqrt(s2 * s2 + 16.0 / 32) / std::sqrt(n), se_l = std::sqrt(s2 * s2) / std::sqrt(n);
  CHECK(std::abs(l.last("granular_temperature_global") - g_ref) < 5 * se_g);
  CHECK(std::abs(l.last("granular_temperature") - l_ref) < 5 * se_l + 1e-4 * l_ref);
}
