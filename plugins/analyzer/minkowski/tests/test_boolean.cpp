// Boolean model: Poisson points (intensity rho, Poisson number of points in a periodic box) with
// balls (discs) of radius R. The densities of the union are compared with the analytic formulas
// of docs/minkowski.md (h with the pi^2/32 coefficient) within 3
// standard errors of the mean over independent realisations, from small R until the volume
// fraction exceeds 0.99 (the last radius of the grid has v = 0.992); the effective functionals of
// Poisson points must be 0 within 3 standard errors at every radius of the grid: averaged, then
// inverted (plain and jackknife bias-corrected, jackknife errors); inverted per realisation, then
// averaged, where v <= 0.95 (beyond, the per-realisation inversion of noisy densities, with terms
// ~ 1/(1-v)^3 that cancel, is biased by more than its standard error: the two averaging orders
// differ, as the thesis found). The inversion itself is exact (round trip of the Boolean densities,
// first test case). The "long" cases use more and larger realisations, and one of them 300
// realisations of 4000 points at v = 0.99 ... 0.995 in 3D at rho = 1, where an earlier 100-realisation
// run had vbar_3 3.4 standard errors from 0 (docs/minkowski.md: 600 realisations with fresh seeds
// gave +0.03 +- 0.11 and -0.10 +- 0.09 there).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <random>
#include <vector>

#include "union_geometry.hpp"

using namespace modmd::minkowski;

namespace {

struct Stats {
  std::vector<double> s, s2;
  int n = 0;
  explicit Stats(std::size_t m) : s(m, 0.0), s2(m, 0.0) {}
  void add(const std::vector<double>& v) {
    for (std::size_t i = 0; i < v.size(); ++i)
      if (std::isfinite(v[i])) {
        s[i] += v[i];
        s2[i] += v[i] * v[i];
      }
    ++n;
  }
  double mean(std::size_t i) const { return s[i] / n; }
  double se(std::size_t i) const {
    const double m = mean(i);
    return std::sqrt(std::max(0.0, (s2[i] / n - m * m) * n / (n - 1)) / n);
  }
};

// Runs `reps` realisations in D dimensions at intensity rho with <N> = mean_n; checks
// phi_nu (densities / (rho M_nu(ball))) against the Boolean formulas and vbar_nu against 0.
// Returns the largest |z| seen.
// The radius at which the Boolean volume fraction 1 - exp(-eta) is v.
double radius_at(int D, double rho, double v) {
  const double eta = -std::log(1 - v);
  return D == 3 ? std::cbrt(3 * eta / (4 * M_PI * rho)) : std::sqrt(eta / (M_PI * rho));
}

// nr radii from 0.1 R_max to R_max, R_max where the volume fraction is 0.992 (the first grid
// point beyond 0.99 is the last one)
std::vector<double> grid(int D, double rho, int nr) {
  const double rmax = radius_at(D, rho, 0.992);
  std::vector<double> radii;
  for (int i = 0; i < nr; ++i) radii.push_back(rmax * (0.1 + 0.9 * i / (nr - 1.0)));
  return radii;
}

// vbar_max: the largest volume fraction where vbar (average, then invert) is checked; beyond it
// printed only (MINKOWSKI_PRINT=1).
double run(int D, double rho, double mean_n, int reps, const std::vector<double>& radii, std::uint64_t seed,
           bool print, double vbar_max = 1.0) {
  const double L = std::pow(mean_n / rho, 1.0 / D), vol = std::pow(L, D);
  const int nr = static_cast<int>(radii.size());
  const int F = D + 1;
  Stats phi(nr * F), vbar(nr * F);
  std::vector<std::vector<double>> dens;  // per realisation: the F densities per radius
  std::mt19937_64 gen(seed);
  std::poisson_distribution<int> pn(mean_n);
  std::uniform_real_distribution<double> u(0, L);
  for (int rep = 0; rep < reps; ++rep) {
    const int n = pn(gen);
    std::vector<double> p(nr * F), vb(nr * F);
    if (D == 3) {
      std::vector<std::array<double, 3>> x(n);
      for (auto& q : x) q = {u(gen), u(gen), u(gen)};
      const auto f = union_of_balls(x, {L, L, L}, {true, true, true}, radii);
      for (int r = 0; r < nr; ++r) {
        const double m[4] = {f[r].volume / vol, f[r].area / vol, f[r].mean_curvature / vol, f[r].euler / vol};
        for (int nu = 0; nu < 4; ++nu) p[r * F + nu] = m[nu] / (rho * mnu_ball(nu, radii[r]));
        const auto e = effective3(rho, radii[r], m[0], m[1], m[2], m[3]);
        for (int nu = 0; nu < 4; ++nu) vb[r * F + nu] = e[nu] - 1;
      }
    } else {
      std::vector<std::array<double, 2>> x(n);
      for (auto& q : x) q = {u(gen), u(gen)};
      const auto f = union_of_discs(x, {L, L}, {true, true}, radii);
      for (int r = 0; r < nr; ++r) {
        const double m[3] = {f[r].area / vol, f[r].perimeter / vol, f[r].euler / vol};
        for (int nu = 0; nu < 3; ++nu) p[r * F + nu] = m[nu] / (rho * mnu_disc(nu, radii[r]));
        const auto e = effective2(rho, radii[r], m[0], m[1], m[2]);
        for (int nu = 0; nu < 3; ++nu) vb[r * F + nu] = e[nu] - 1;
      }
    }
    phi.add(p);
    vbar.add(vb);
    std::vector<double> d(nr * F);
    for (int i = 0; i < nr * F; ++i) d[i] = p[i] * rho * (D == 3 ? mnu_ball(i % F, radii[i / F]) : mnu_disc(i % F, radii[i / F]));
    dens.push_back(d);
  }
  // average, then invert; jackknife
  auto invert = [&](const std::vector<double>& m, int r) {
    std::vector<double> e(F);
    if (D == 3) {
      const auto a = effective3(rho, radii[r], m[r * F], m[r * F + 1], m[r * F + 2], m[r * F + 3]);
      for (int nu = 0; nu < F; ++nu) e[nu] = a[nu] - 1;
    } else {
      const auto a = effective2(rho, radii[r], m[r * F], m[r * F + 1], m[r * F + 2]);
      for (int nu = 0; nu < 3; ++nu) e[nu] = a[nu] - 1;
    }
    return e;
  };
  std::vector<double> mean_d(nr * F, 0.0);
  for (const auto& d : dens)
    for (int i = 0; i < nr * F; ++i) mean_d[i] += d[i] / reps;
  double zmax = 0;
  for (int r = 0; r < nr; ++r) {
    const double vfrac = mean_d[r * F];
    const auto e = invert(mean_d, r);
    std::vector<double> js(F, 0.0), js2(F, 0.0);
    for (int k = 0; k < reps; ++k) {
      std::vector<double> m(nr * F);
      for (int i = 0; i < nr * F; ++i) m[i] = (mean_d[i] * reps - dens[k][i]) / (reps - 1);
      const auto ek = invert(m, r);
      for (int nu = 0; nu < F; ++nu) {
        js[nu] += ek[nu] / reps;
        js2[nu] += ek[nu] * ek[nu] / reps;
      }
    }
    for (int nu = 0; nu < F; ++nu) {
      const double se = std::sqrt(std::max(0.0, js2[nu] - js[nu] * js[nu]) * (reps - 1));
      const double z = se > 0 ? e[nu] / se : 0.0;
      if (print) std::printf("D=%d rho=%g R=%.4f nu=%d average-then-invert vbar=%+.5f +- %.5f z=%+.2f\n", D, rho, radii[r], nu, e[nu], se, z);
      INFO("average then invert: D=" << D << " rho=" << rho << " R=" << radii[r] << " v=" << vfrac << " nu=" << nu << " vbar " << e[nu] << " +- " << se);
      if (vfrac <= vbar_max) {
        CHECK(std::fabs(z) < 3.0);
        zmax = std::max(zmax, std::fabs(z));
      }
      // jackknife bias correction of average-then-invert (removes the O(1/reps) bias of the
      // nonlinear inversion of the averaged densities), checked like the plain estimator
      const double ejk = reps * e[nu] - (reps - 1) * js[nu], zjk = se > 0 ? ejk / se : 0.0;
      if (print) std::printf("D=%d rho=%g R=%.4f v=%.4f nu=%d jackknife vbar=%+.5f +- %.5f z=%+.2f\n", D, rho, radii[r], vfrac, nu, ejk, se, zjk);
      INFO("jackknife-corrected average then invert: D=" << D << " rho=" << rho << " R=" << radii[r] << " v=" << vfrac << " nu=" << nu << " vbar " << ejk << " +- " << se);
      if (vfrac <= vbar_max) {
        CHECK(std::fabs(zjk) < 3.0);
        zmax = std::max(zmax, std::fabs(zjk));
      }
    }
  }
  for (int r = 0; r < nr; ++r)
    for (int nu = 0; nu < F; ++nu) {
      const bool invert_ok = phi.mean(r * F) * rho * (D == 3 ? mnu_ball(0, radii[r]) : mnu_disc(0, radii[r])) <= 0.95;
      const double want = D == 3 ? boolean_phi3(nu, rho, radii[r]) : boolean_phi2(nu, rho, radii[r]);
      const std::size_t i = r * F + nu;
      const double se = phi.se(i), z = se > 0 ? (phi.mean(i) - want) / se : 0.0;
      const double zv = vbar.se(i) > 0 ? vbar.mean(i) / vbar.se(i) : 0.0;
      if (print)
        std::printf("D=%d rho=%g R=%.4f nu=%d phi=%.6f +- %.6f boolean=%.6f z=%+.2f  vbar=%+.5f +- %.5f z=%+.2f\n", D,
                    rho, radii[r], nu, phi.mean(i), se, want, z, vbar.mean(i), vbar.se(i), zv);
      INFO("D=" << D << " rho=" << rho << " R=" << radii[r] << " nu=" << nu << " phi=" << phi.mean(i) << " +- " << se
                << " boolean " << want << "; vbar " << vbar.mean(i) << " +- " << vbar.se(i));
      CHECK(std::fabs(z) < 3.0);
      if (invert_ok) CHECK(std::fabs(zv) < 3.0);
      zmax = std::max({zmax, std::fabs(z), invert_ok ? std::fabs(zv) : 0.0});
    }
  return zmax;
}
}  // namespace

TEST_CASE("the inversion of the Boolean formulas is exact (round trip)") {
  for (double rho : {0.2, 1.0, 3.0})
    for (double R : {0.1, 0.5, 0.9, 1.2}) {
      double d[4];
      for (int nu = 0; nu < 4; ++nu) d[nu] = boolean_phi3(nu, rho, R) * rho * mnu_ball(nu, R);
      if (1 - d[0] < 1e-6) continue;
      const auto e = effective3(rho, R, d[0], d[1], d[2], d[3]);
      for (int nu = 0; nu < 4; ++nu) CHECK(e[nu] == doctest::Approx(1.0).epsilon(1e-9));
      double d2[3];
      for (int nu = 0; nu < 3; ++nu) d2[nu] = boolean_phi2(nu, rho, R) * rho * mnu_disc(nu, R);
      const auto f = effective2(rho, R, d2[0], d2[1], d2[2]);
      for (int nu = 0; nu < 3; ++nu) CHECK(f[nu] == doctest::Approx(1.0).epsilon(1e-9));
    }
  // and the 3D phi_2 formula is the one with pi^2/32 (Miles): a wrong coefficient fails here
  CHECK(boolean_phi3(2, 1.0, 1.0) == doctest::Approx((1 - 3 * M_PI * M_PI / 32 * 4 * M_PI / 3) * std::exp(-4 * M_PI / 3)));
}

// The default (quick) cases: 16 - 20 realisations are too few for vbar beyond v = 0.99, where the
// inverted combination is carried by a few dozen small cavities per realisation and its mean over
// 16 is far from Gaussian (3D rho = 1: vbar_3 = +1.5 +- 0.43 at v = 0.991 for this seed); vbar is
// checked there by the long cases, phi_nu everywhere.
TEST_CASE("boolean model, 3D, two densities") {
  const bool print = std::getenv("MINKOWSKI_PRINT") != nullptr;
  run(3, 1.0, 800, 16, grid(3, 1.0, 14), 101, print, 0.99);
  run(3, 0.2, 800, 16, grid(3, 0.2, 14), 202, print, 0.99);
}

TEST_CASE("boolean model, 2D, two densities") {
  const bool print = std::getenv("MINKOWSKI_PRINT") != nullptr;
  run(2, 1.0, 2000, 20, grid(2, 1.0, 16), 303, print, 0.99);
  run(2, 0.2, 2000, 20, grid(2, 0.2, 16), 404, print, 0.99);
}

TEST_CASE("long boolean model, 3D and 2D") {
  const bool print = std::getenv("MINKOWSKI_PRINT") != nullptr;
  run(3, 1.0, 4000, 100, grid(3, 1.0, 24), 505, print);
  run(3, 0.2, 4000, 100, grid(3, 0.2, 24), 606, print);
  run(2, 1.0, 10000, 100, grid(2, 1.0, 24), 707, print);
  run(2, 0.2, 10000, 100, grid(2, 0.2, 24), 808, print);
}

TEST_CASE("long boolean model near full coverage: 3D, rho = 1, 300 x 4000 points, v = 0.99 ... 0.995") {
  const bool print = std::getenv("MINKOWSKI_PRINT") != nullptr;
  std::vector<double> radii;
  for (double v : {0.95, 0.99, 0.991, 0.995}) radii.push_back(radius_at(3, 1.0, v));
  run(3, 1.0, 4000, 300, radii, 7, print);
}
