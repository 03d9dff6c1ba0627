// The voxel reference (reference.hpp: counting grid points inside the union, what the thesis'
// program did) against the exact volume: its error falls with the grid spacing h, and the
// exact value is what it converges to. Prints the table used in docs/minkowski.md.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "reference.hpp"
#include "union_geometry.hpp"

TEST_CASE("voxel volume converges to the exact volume") {
  std::mt19937_64 gen(11);
  const double L = 4.0;
  std::uniform_real_distribution<double> u(0, L);
  std::vector<std::array<double, 3>> c(60);
  for (auto& p : c) p = {u(gen), u(gen), u(gen)};
  for (double R : {0.4, 0.8}) {
    const double exact = modmd::minkowski::union_of_balls(c, {L, L, L}, {true, true, true}, {R})[0].volume;
    double first = 0, last = 0;
    std::printf("# R = %.2f exact V = %.12f\n#   n        h       V_voxel      rel_error\n", R, exact);
    for (int n : {8, 16, 32, 64, 128, 256}) {
      const double v = mref::voxel_volume(c, {L, L, L}, R, n);
      const double err = std::fabs(v - exact) / exact;
      std::printf("%5d %8.5f %14.8f %12.3e\n", n, L / n, v, err);
      if (n == 16) first = err;
      last = err;
    }
    CHECK(last < first / 10);  // h 16x smaller: error at least 10x smaller
    CHECK(last < 1e-3);
  }
}

namespace {
using modmd::minkowski::union_of_balls;
using modmd::minkowski::union_of_discs;
// random rotation (uniform: normalised random quaternion)
std::array<double, 9> rotation(std::mt19937_64& g) {
  std::normal_distribution<double> n01;
  double q[4], s = 0;
  for (double& v : q) {
    v = n01(g);
    s += v * v;
  }
  s = std::sqrt(s);
  const double w = q[0] / s, x = q[1] / s, y = q[2] / s, z = q[3] / s;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
          2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)};
}
}  // namespace

// 3D, free space: 14 balls (a cluster with tunnels: chi != 1). Volume and chi from one grid
// orientation; area and H averaged over M random rotations of the point set (the grid-axis
// Crofton estimators are direction dependent). The independent reference is the exact method.
TEST_CASE("voxel estimators of V, A, H, chi converge (3D, free space, rotation average)") {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(0, 2.2);
  std::vector<std::array<double, 3>> c(14);
  for (auto& p : c) p = {u(gen), u(gen), u(gen)};
  // R = 0.45: the exact chi is 3 on [0.420, 0.550] (scan in steps of 0.002; it is 4 on
  // [0.408, 0.418]; balls 0 and 11 touch at R = 0.4191). Guard, with the exact method: chi
  // constant on R +- 0.03. (std::uniform_real_distribution is implementation-defined: with another
  // standard library the points differ, and this guard says whether R is still clear of events.)
  const double R = 0.45;
  const auto ex = union_of_balls(c, {1, 1, 1}, {false, false, false}, {R})[0];
  {
    std::vector<double> scan;
    for (int k = -15; k <= 15; ++k) scan.push_back(R + 0.002 * k);
    int same = 0;
    for (const auto& e : union_of_balls(c, {1, 1, 1}, {false, false, false}, scan)) same += e.euler == ex.euler;
    CHECK(same == static_cast<int>(scan.size()));
  }
  const std::vector<double> rad(c.size(), R);
  constexpr int M = 8;
  std::vector<std::array<double, 9>> rot(M);
  for (auto& q : rot) q = rotation(gen);
  // direction-sampling bound of the area estimator: w(n) = 2 <|n . u_k|> over the 3M axes
  double wmin = 1e9, wmax = -1e9;
  for (int s = 0; s < 20000; ++s) {
    const double zz = 1 - (2 * s + 1) / 20000.0, rr = std::sqrt(1 - zz * zz), ph = s * 2.399963229728653;
    const double n[3] = {rr * std::cos(ph), rr * std::sin(ph), zz};
    double w = 0;
    for (const auto& q : rot)
      for (int k = 0; k < 3; ++k) w += std::fabs(q[3 * k] * n[0] + q[3 * k + 1] * n[1] + q[3 * k + 2] * n[2]);
    w *= 2.0 / (3 * M);
    wmin = std::min(wmin, w);
    wmax = std::max(wmax, w);
  }
  std::printf("# 3D exact: V = %.10f A = %.10f H = %.10f chi = %g; area direction bound w in [%.4f, %.4f]\n", ex.volume,
              ex.area, ex.mean_curvature, ex.euler, wmin, wmax);
  std::printf("# voxel3\n#      h        V_err        A_err    A_rot_se        H_err    H_rot_se  chi_vox  chi_raw\n");
  const std::array<double, 9> id{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> eV, eA, eH, seA, seH;
  std::vector<double> chis, raws;
  const std::vector<double> hs{0.2, 0.1, 0.05, 0.025};
  for (double h : hs) {
    const auto im = mref::digitise_free<3>(c, rad, h, id);
    const auto f = mref::voxel_functionals(im, true, false);
    const long raw = mref::voxel_euler(im);  // without the closing
    double sA = 0, sA2 = 0, sH = 0, sH2 = 0;
    for (const auto& q : rot) {
      const auto g = mref::voxel_functionals(mref::digitise_free<3>(c, rad, h, q), false, true);
      sA += g.area / M;
      sA2 += g.area * g.area / M;
      sH += g.mean_curvature / M;
      sH2 += g.mean_curvature * g.mean_curvature / M;
    }
    eV.push_back((f.volume - ex.volume) / ex.volume);
    eA.push_back((sA - ex.area) / ex.area);
    eH.push_back((sH - ex.mean_curvature) / ex.mean_curvature);
    seA.push_back(std::sqrt(std::max(0.0, sA2 - sA * sA) / (M - 1)) / ex.area);
    seH.push_back(std::sqrt(std::max(0.0, sH2 - sH * sH) / (M - 1)) / ex.mean_curvature);
    chis.push_back(f.euler);
    raws.push_back(static_cast<double>(raw));
    std::printf("%8.4f %12.3e %12.3e %11.2e %12.3e %11.2e %8g %8ld\n", h, eV.back(), eA.back(), seA.back(), eH.back(),
                seH.back(), f.euler, raw);
  }
  // reference: the exact V, A, H, chi above. Volume: second order. chi (with the closing): exact
  // on the finest grid, h = 0.025: the event 0.03 below R is a contact forming (at R = 0.45 its
  // neck has radius ~ sqrt(2 R 0.03) = 0.16 = 6.7 h), the next above is 0.10 away. The coarser
  // grids and the raw count (wedge problem, docs/minkowski.md) are printed, not asserted: the
  // closing bridges gaps up to ~2.5 h (this cluster at R = 0.52, h = 0.025: chi 2 for 3), see the
  // fixed cluster below for a deterministic check. A: falls, and ends
  // within the direction bound plus 3 standard errors of the rotation average plus 0.5 %.
  CHECK(std::fabs(eV.back()) < std::fabs(eV.front()) / 10);
  CHECK(chis.back() == ex.euler);
  CHECK(std::fabs(eA.back()) < std::fabs(eA.front()));
  CHECK(std::fabs(eA.back()) < std::max(std::fabs(wmin - 1), std::fabs(wmax - 1)) + 3 * seA.back() + 0.005);
  // H (slice Euler characteristics) has a systematic negative bias (slices within ~2.5 h of a
  // height where their exact chi changes come out with chi too small: near-touching discs are
  // bridged by the digitisation and the closing), far larger than the rotation standard error (-2.7 % against 0.16 % at h = 0.025), so it is not
  // compared with the standard error: the bias must shrink at every refinement, by 3x from
  // h = 0.2 to 0.025 (observed 3.5x; about h^0.5, and -1.9 % at h = 0.0125 offline,
  // docs/minkowski.md), and end below 4 %.
  for (std::size_t k = 0; k + 1 < eH.size(); ++k) CHECK(std::fabs(eH[k + 1]) < std::fabs(eH[k]));
  CHECK(std::fabs(eH.back()) < std::fabs(eH.front()) / 3);
  CHECK(std::fabs(eH.back()) < 0.04);
}

// 3D Euler characteristic of a fixed, well-separated cluster, where the digitisation is not
// ambiguous: a ring of 8 overlapping balls (a solid torus, chi = 0; necks of radius 0.198, gaps
// between non-neighbours 0.70, hole radius 0.70), a dimer (chi = 1, 0.36 from the ring) and an
// isolated ball (chi = 1): chi = 2, every feature >= 2 h at h = 0.1, >= 4 h at h <= 0.05. Reference: the exact
// method (and the analytic value 2); chi with the closing checked at h = 0.1, 0.05 in the grid
// orientation and 4 random ones, at h = 0.025 in two.
// The raw count (no closing) is printed only: one orientation gives 1 at h = 0.05 and 0.025
// (background wedge voxels at the necks, docs/minkowski.md).
TEST_CASE("voxel chi is exact for a well-separated cluster (3D)") {
  std::vector<std::array<double, 3>> c;
  for (int k = 0; k < 8; ++k) c.push_back({1.2 * std::cos(k * mref::pi / 4), 1.2 * std::sin(k * mref::pi / 4), 0.0});
  c.push_back({2.5, -0.4, 0.0});
  c.push_back({2.5, 0.4, 0.0});
  c.push_back({0.0, 0.0, 1.6});
  const double R = 0.5;
  const std::vector<double> rad(c.size(), R);
  const auto ex = union_of_balls(c, {1, 1, 1}, {false, false, false}, {R})[0];
  CHECK(ex.euler == 2);
  std::mt19937_64 gen(3);
  std::vector<std::array<double, 9>> rot{{1, 0, 0, 0, 1, 0, 0, 0, 1}};
  for (int k = 0; k < 4; ++k) rot.push_back(rotation(gen));
  std::printf("# fixed cluster 3D chi (exact %g): h, chi per orientation (closing 1 / raw)\n", ex.euler);
  for (double h : {0.1, 0.05, 0.025}) {
    std::printf("%6.3f", h);
    for (std::size_t k = 0; k < (h < 0.03 ? 2 : rot.size()); ++k) {
      const auto im = mref::digitise_free<3>(c, rad, h, rot[k]);
      const double chi = mref::voxel_functionals(im, true, false).euler;
      const long raw = mref::voxel_euler(im);
      std::printf("  %g/%ld", chi, raw);
      CHECK(chi == ex.euler);
    }
    std::printf("\n");
  }
}

// 2D, free space: 40 discs; the perimeter averaged over 16 rotations by m pi / 32 (with the two
// axes: 32 equally spaced directions, direction bias of the Crofton estimator within
// [-8.0e-4, +4.0e-4]); area and chi from one orientation. Periodic: chi of the digitised torus.
TEST_CASE("pixel estimators of area, perimeter, chi converge (2D)") {
  std::mt19937_64 gen(9);
  std::uniform_real_distribution<double> u(0, 4);
  std::vector<std::array<double, 2>> c(40);
  for (auto& p : c) p = {u(gen), u(gen)};
  // R = 0.62: the exact chi is 1 on [0.582, 0.664] (the widest window of constant chi in
  // R = 0.20 .. 0.70, scan in steps of 0.002), so the nearest topological event is >= 0.038 in R
  // (3 h at h = 0.0125); checked with the exact method on R +- 0.036.
  const double R = 0.62;
  const auto ex = union_of_discs(c, {1, 1}, {false, false}, {R})[0];
  {
    std::vector<double> scan;
    for (int k = -18; k <= 18; ++k) scan.push_back(R + 0.002 * k);
    int same = 0;
    for (const auto& e : union_of_discs(c, {1, 1}, {false, false}, scan)) same += e.euler == ex.euler;
    CHECK(same == static_cast<int>(scan.size()));
  }
  const std::vector<double> rad(c.size(), R);
  std::printf("# 2D exact: area = %.10f P = %.10f chi = %g\n# pixel2\n#      h     area_err        P_err  chi_pix  chi_raw\n",
              ex.area, ex.perimeter, ex.euler);
  std::vector<double> eA, eP, chis;
  for (double h : {0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125}) {
    const auto im = mref::digitise_free<2>(c, rad, h, {1, 0, 0, 1});
    const auto f = mref::voxel_functionals(im);
    const long raw = mref::voxel_euler(im);
    double P = 0;
    for (int m = 0; m < 16; ++m) {
      const double t = m * mref::pi / 32;
      P += mref::voxel_functionals(mref::digitise_free<2>(c, rad, h, {std::cos(t), -std::sin(t), std::sin(t), std::cos(t)}))
               .perimeter / 16;
    }
    eA.push_back((f.area - ex.area) / ex.area);
    eP.push_back((P - ex.perimeter) / ex.perimeter);
    chis.push_back(f.euler);
    std::printf("%8.5f %12.3e %12.3e %8g %8ld\n", h, eA.back(), eP.back(), f.euler, raw);
  }
  CHECK(std::fabs(eA.back()) < std::fabs(eA.front()) / 30);
  CHECK(std::fabs(eP.back()) < std::fabs(eP.front()) / 10);
  // the perimeter error is first order in h (background wedges at the corners narrower than h
  // are not seen); extrapolated to h = 0 (Richardson, order 1) it must lie within the direction
  // bias [-8.0e-4, +4.0e-4] of the 32 directions (plus 2e-4 for the next order)
  const double eP0 = 2 * eP[eP.size() - 1] - eP[eP.size() - 2];
  std::printf("# perimeter error extrapolated to h = 0: %.3e\n", eP0);
  CHECK(eP0 > -8.1e-4 - 2e-4);
  CHECK(eP0 < 4.1e-4 + 2e-4);
  // chi (reference: the exact chi): with the closing exact on the three finest grids, h <= 0.0125,
  // where the nearest topological event (>= 0.038 in R, guard above) is >= 3 h away
  for (std::size_t k = 3; k < chis.size(); ++k) CHECK(chis[k] == ex.euler);
  // periodic box: chi of the digitised torus (60 discs, L = 5, n = 1024, h = 0.0049), printed
  // for the docs: random sets have topological events (gaps and holes closing) at radii spaced
  // less than a few h apart, and near them the pixel count is wrong (docs/minkowski.md). Equality
  // with the exact chi is asserted only where the nearest event (exact method, scan in steps of
  // 0.002) is >= 0.01 ~ 2 h away in R (6 of the 17 radii; at least 4 required).
  std::uniform_real_distribution<double> u5(0, 5);
  std::vector<std::array<double, 2>> cp(60);
  for (auto& p : cp) p = {u5(gen), u5(gen)};
  std::vector<double> radii;
  for (int k = 0; k <= 16; ++k) radii.push_back(0.15 + 0.05 * k);
  const auto exp = union_of_discs(cp, {5, 5}, {true, true}, radii);
  // distance in R to the nearest change of the exact chi (scan +- 0.05 in steps of 0.002)
  std::vector<double> fine;
  for (double R0 : radii)
    for (int k = -25; k <= 25; ++k) fine.push_back(R0 + 0.002 * k);
  const auto exf = union_of_discs(cp, {5, 5}, {true, true}, fine);
  std::printf("# periodic 2D chi: R exact pixel(n=1024, closing 1) raw  distance to the nearest event (0.05: none within)\n");
  int agree = 0, agree_raw = 0, clear = 0;
  for (std::size_t r = 0; r < radii.size(); ++r) {
    const std::vector<double> rp(cp.size(), radii[r]);
    const auto im = mref::digitise_periodic<2>(cp, rp, {5, 5}, 1024);
    const double cpix = mref::voxel_functionals(im).euler;
    const long raw = mref::voxel_euler(im);
    agree += cpix == exp[r].euler;
    agree_raw += raw == exp[r].euler;
    double dist = 0.05;
    for (int k = -25; k <= 25; ++k)
      if (exf[51 * r + static_cast<std::size_t>(k + 25)].euler != exp[r].euler) dist = std::min(dist, 0.002 * std::abs(k));
    std::printf("%5.2f %4g %4g %4ld %6.3f\n", radii[r], exp[r].euler, cpix, raw, dist);
    if (dist >= 0.01 - 1e-9) {
      ++clear;
      CHECK(cpix == exp[r].euler);
    }
  }
  std::printf("# pixel chi exact at %d of %zu radii (raw count: %d); %d radii >= 0.01 from an event\n", agree,
              radii.size(), agree_raw, clear);
  CHECK(clear >= 4);
  const std::vector<double> full(cp.size(), 3.0);
  CHECK(mref::voxel_functionals(mref::digitise_periodic<2>(cp, full, {5, 5}, 64)).euler == 0.0);
}
