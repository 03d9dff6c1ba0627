// Exact cases of the union-of-balls geometry (plugins/analyzer/minkowski/union_geometry.*)
// against closed forms (single ball, lens formulas (docs/minkowski.md), ball in its own periodic cube)
// and against the independent boundary integration of reference.hpp.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "reference.hpp"
#include "union_geometry.hpp"

using namespace modmd::minkowski;
using mref::pi;

namespace {
const std::array<bool, 3> free3{false, false, false};
const std::array<bool, 3> per3{true, true, true};
const std::array<bool, 2> free2{false, false};
const std::array<bool, 2> per2{true, true};

void close(double got, double want, double rel, const char* what) {
  INFO(what << ": got " << got << " want " << want);
  CHECK(std::fabs(got - want) <= rel * std::max(1.0, std::fabs(want)));
}
Functionals3 one3(const std::vector<std::array<double, 3>>& x, double R, std::array<double, 3> L = {1, 1, 1},
                  std::array<bool, 3> per = free3) {
  return union_of_balls(x, L, per, {R})[0];
}
Functionals2 one2(const std::vector<std::array<double, 2>>& x, double R, std::array<double, 2> L = {1, 1},
                  std::array<bool, 2> per = free2) {
  return union_of_discs(x, L, per, {R})[0];
}
// lens of two balls at distance d (the kernels of docs/minkowski.md times the single-ball values)
Functionals3 lens(double R, double d) {
  const double x = d / (2 * R);
  return {4 * pi * R * R * R / 3 * (1 - 1.5 * x + 0.5 * x * x * x), 4 * pi * R * R * (1 - x),
          4 * pi * R * (1 - x + 0.5 * std::sqrt(1 - x * x) * std::asin(x)), 1};
}
}  // namespace

TEST_CASE("one ball and one disc: V, A, H, chi and area, perimeter, chi") {
  for (double R : {1e-3, 0.3, 1.0, 7.5}) {
    const auto f = one3({{0.2, -0.4, 1.1}}, R);
    close(f.volume, 4 * pi * R * R * R / 3, 1e-12, "V");
    close(f.area, 4 * pi * R * R, 1e-12, "A");
    close(f.mean_curvature, 4 * pi * R, 1e-12, "H");
    CHECK(f.euler == 1.0);
    const auto g = one2({{0.2, -0.4}}, R);
    close(g.area, pi * R * R, 1e-12, "area");
    close(g.perimeter, 2 * pi * R, 1e-12, "perimeter");
    CHECK(g.euler == 1.0);
  }
}

TEST_CASE("two overlapping balls: the lens formulas") {
  const double R = 1.3;
  for (double d : {0.01, 0.5, 1.0, 2.0, 2.5, 2.599}) {
    const auto f = one3({{0, 0, 0}, {d * 0.6, d * 0.8, 0}}, R);
    const auto l = lens(R, d);
    INFO("d = " << d);
    close(f.volume, 2 * mnu_ball(0, R) - l.volume, 1e-10, "V");
    close(f.area, 2 * mnu_ball(1, R) - l.area, 1e-10, "A");
    close(f.mean_curvature, 2 * mnu_ball(2, R) - l.mean_curvature, 1e-10, "H");
    CHECK(f.euler == 1.0);
  }
}

TEST_CASE("two discs: the 2D lens") {
  const double R = 0.7;
  for (double d : {0.05, 0.7, 1.2, 1.39}) {
    const double x = d / (2 * R);
    const double lens_area = 2 * R * R * (std::acos(x) - x * std::sqrt(1 - x * x));
    const double lens_per = 4 * R * std::acos(x);
    const auto g = one2({{1, 1}, {1 + d / std::sqrt(2.0), 1 + d / std::sqrt(2.0)}}, R);
    close(g.area, 2 * pi * R * R - lens_area, 1e-10, "area");
    close(g.perimeter, 4 * pi * R - lens_per, 1e-10, "perimeter");
    CHECK(g.euler == 1.0);
  }
}

TEST_CASE("touching and separate balls") {
  const double R = 0.5;
  const auto f = one3({{0, 0, 0}, {1, 0, 0}}, R);  // touching at one point
  close(f.volume, 2 * mnu_ball(0, R), 1e-12, "V");
  close(f.area, 2 * mnu_ball(1, R), 1e-12, "A");
  close(f.mean_curvature, 2 * mnu_ball(2, R), 1e-12, "H");
  CHECK(f.euler == 1.0);  // closed balls: connected
  const auto s = one3({{0, 0, 0}, {1.0 + 1e-9, 0, 0}}, R);
  CHECK(s.euler == 2.0);
  const auto g = one2({{0, 0}, {0, 1}}, R);
  close(g.area, 2 * pi * R * R, 1e-12, "2D area");
  CHECK(g.euler == 1.0);
}

TEST_CASE("coincident centres are one ball") {
  const double R = 0.8;
  const auto f = one3({{0.1, 0.2, 0.3}, {0.1, 0.2, 0.3}, {0.1, 0.2, 0.3}}, R);
  close(f.volume, mnu_ball(0, R), 1e-12, "V");
  close(f.mean_curvature, mnu_ball(2, R), 1e-12, "H");
  CHECK(f.euler == 1.0);
  // nearly coincident: continuous
  const auto n = one3({{0.1, 0.2, 0.3}, {0.1 + 1e-9, 0.2, 0.3}}, R);
  close(n.volume, mnu_ball(0, R), 1e-8, "V near");
  close(n.mean_curvature, mnu_ball(2, R), 1e-8, "H near");
  const auto g = one2({{0.1, 0.2}, {0.1, 0.2}}, R);
  close(g.area, pi * R * R, 1e-12, "2D");
}

TEST_CASE("three mutually overlapping balls against boundary integration") {
  // triple intersection non-empty (chi = 1) and empty (a ring, chi = 0)
  struct Case {
    std::vector<std::array<double, 3>> c;
    double R, chi;
  };
  const double s3 = std::sqrt(3.0);
  const std::vector<Case> cases = {
      {{{0, 0, 0}, {1.1, 0.2, 0.1}, {0.4, 0.9, -0.3}}, 0.8, 1},
      {{{0, 0, 0}, {2, 0, 0}, {1, s3, 0}}, 1.1, 0},  // side 2, circumradius 1.1547 > R: empty core
      {{{0, 0, 0}, {2, 0, 0}, {1, s3, 0}}, 1.2, 1},
  };
  for (const auto& cs : cases) {
    const auto f = one3(cs.c, cs.R);
    const auto r = mref::boundary_balls(cs.c, cs.R, {0, 1, 2});
    close(f.volume, r.volume, 1e-10, "V");
    close(f.area, r.area, 1e-10, "A");
    close(f.mean_curvature, r.mean_curvature, 1e-10, "H");
    CHECK(f.euler == cs.chi);
    std::vector<std::array<double, 2>> c2;
    for (const auto& p : cs.c) c2.push_back({p[0], p[1]});
    const auto g = one2(c2, cs.R);
    const auto q = mref::boundary_discs(c2, cs.R);
    close(g.area, q.area, 1e-10, "2D area");
    close(g.perimeter, q.perimeter, 1e-10, "2D perimeter");
  }
}

TEST_CASE("cospherical: the 8 corners of a cube") {
  std::vector<std::array<double, 3>> c;
  for (int i = 0; i < 8; ++i) c.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  std::vector<int> own{0, 1, 2, 3, 4, 5, 6, 7};
  // R in (1/2, 1/sqrt2): 12 lenses, chi = 8 - 12; (1/sqrt2, sqrt3/2): a hollow shell, chi = 2
  for (auto [R, chi] : {std::pair{0.4, 8.0}, {0.6, -4.0}, {0.75, 2.0}, {0.9, 1.0}}) {
    INFO("R = " << R);
    const auto f = one3(c, R);
    const auto r = mref::boundary_balls(c, R, own);
    close(f.volume, r.volume, 1e-10, "V");
    close(f.area, r.area, 1e-10, "A");
    close(f.mean_curvature, r.mean_curvature, 1e-10, "H");
    CHECK(f.euler == chi);
    if (R == 0.6) close(f.volume, 8 * mnu_ball(0, R) - 12 * lens(R, 1).volume, 1e-12, "lenses");
  }
  // squares in 2D: 4 cocircular points
  std::vector<std::array<double, 2>> q{{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  for (auto [R, chi] : {std::pair{0.6, 0.0}, {0.72, 1.0}}) {
    const auto g = one2(q, R);
    const auto r = mref::boundary_discs(q, R);
    close(g.area, r.area, 1e-10, "2D area");
    close(g.perimeter, r.perimeter, 1e-10, "2D perimeter");
    CHECK(g.euler == chi);
  }
}

TEST_CASE("random clusters against boundary integration, 2D and 3D") {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(0, 2);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::array<double, 3>> c(7);
    for (auto& p : c) p = {u(gen), u(gen), u(gen)};
    const double R = 0.45 + 0.2 * trial;
    const auto f = one3(c, R);
    const auto r = mref::boundary_balls(c, R, {0, 1, 2, 3, 4, 5, 6});
    close(f.volume, r.volume, 1e-10, "V");
    close(f.area, r.area, 1e-10, "A");
    close(f.mean_curvature, r.mean_curvature, 1e-10, "H");
    std::vector<std::array<double, 2>> c2(30);
    for (auto& p : c2) p = {u(gen), u(gen)};
    const auto g = one2(c2, R);
    const auto q = mref::boundary_discs(c2, R);
    close(g.area, q.area, 1e-10, "2D area");
    close(g.perimeter, q.perimeter, 1e-10, "2D perimeter");
  }
}

TEST_CASE("a ball overlapping its own periodic images") {
  const double L = 2.0;
  const std::array<double, 3> box{L, L, L};
  // L/2 < R < L/sqrt2: the ball minus six caps; three circles in the torus; chi = 1 - 3
  for (double R : {1.05, 1.3, 1.4}) {
    const double h = R - L / 2, rho = std::sqrt(R * R - L * L / 4);
    for (const auto& x : {std::array<double, 3>{0.3, 1.9, 1.0}, std::array<double, 3>{-5.7, 11.0, 0.0}}) {
      const auto f = one3({x}, R, box, per3);
      close(f.volume, 4 * pi * R * R * R / 3 - 6 * pi * h * h * (3 * R - h) / 3, 1e-11, "V");
      close(f.area, 4 * pi * R * R - 12 * pi * R * h, 1e-11, "A");
      close(f.mean_curvature, (4 * pi * R * R - 12 * pi * R * h) / R - 3 * pi * rho * 2 * std::asin(L / (2 * R)),
            1e-11, "H");
      CHECK(f.euler == -2.0);
    }
  }
  // L/sqrt2 < R < sqrt3 L/2: the torus minus a ball-like hole, chi = 1; filled: chi(T^3) = 0
  {
    const auto f = one3({{0.5, 0.5, 0.5}}, 1.6, box, per3);
    CHECK(f.euler == 1.0);
    // the periodic reference: exposed area and H of the original sphere among its images
    std::vector<std::array<double, 3>> c{{0.5, 0.5, 0.5}};
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int e = -1; e <= 1; ++e)
          if (a || b || e) c.push_back({0.5 + a * L, 0.5 + b * L, 0.5 + e * L});
    const auto r = mref::boundary_balls(c, 1.6, {0}, false);
    close(f.area, r.area, 1e-10, "A");
    close(f.mean_curvature, r.mean_curvature, 1e-10, "H");
  }
  for (double R : {std::sqrt(3.0) + 1e-9, 2.5, 10.0}) {
    const auto f = one3({{0.5, 0.5, 0.5}}, R, box, per3);
    close(f.volume, L * L * L, 1e-11, "filled V");
    CHECK(std::fabs(f.area) < 1e-9);
    CHECK(std::fabs(f.mean_curvature) < 1e-9);
    CHECK(f.euler == 0.0);
  }
  // 2D: disc in its own periodic square
  for (double R : {1.2, 1.4}) {
    const auto g = one2({{0.3, 0.4}}, R, {L, L}, per2);
    const double t = std::acos(L / (2 * R));  // half angle of each cut
    close(g.area, pi * R * R - 4 * (R * R * t - (L / 2) * R * std::sin(t)), 1e-11, "2D area");
    close(g.perimeter, 2 * pi * R - 8 * R * t, 1e-11, "2D perimeter");
    CHECK(g.euler == -1.0);  // two loops of the 2-torus
  }
  const auto g = one2({{0.3, 0.4}}, 1.5, {L, L}, per2);
  close(g.area, L * L, 1e-11, "2D filled");
  CHECK(g.euler == 0.0);
}

TEST_CASE("periodic: dV/dR = A and dA/dR = perimeter by central differences, V monotonic") {
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(0, 5);
  std::vector<std::array<double, 3>> c(60);
  for (auto& p : c) p = {u(gen), u(gen), u(gen)};
  std::vector<double> radii;
  for (int i = 0; i <= 60; ++i) radii.push_back(0.05 * i);
  const double eps = 1e-5;
  std::vector<double> rr;
  for (double R : radii) {
    rr.push_back(R - eps);
    rr.push_back(R);
    rr.push_back(R + eps);
  }
  rr[0] = 0;
  const auto f = union_of_balls(c, {5, 5, 5}, per3, rr);
  for (std::size_t i = 1; i < radii.size(); ++i) {
    const double dv = (f[3 * i + 2].volume - f[3 * i].volume) / (2 * eps);
    INFO("R = " << radii[i]);
    CHECK(std::fabs(dv - f[3 * i + 1].area) <= 1e-5 * std::max(1.0, f[3 * i + 1].area));
    CHECK(f[3 * i + 1].volume >= f[3 * i - 2].volume - 1e-12 * 125);  // to rounding
  }
  CHECK(f.back().volume == doctest::Approx(125.0).epsilon(1e-12));
  std::vector<std::array<double, 2>> c2(200);
  for (auto& p : c2) p = {u(gen), u(gen)};
  const auto g = union_of_discs(c2, {5, 5}, per2, rr);
  for (std::size_t i = 1; i < radii.size(); ++i) {
    const double da = (g[3 * i + 2].area - g[3 * i].area) / (2 * eps);
    CHECK(std::fabs(da - g[3 * i + 1].perimeter) <= 1e-5 * std::max(1.0, g[3 * i + 1].perimeter));
  }
}

TEST_CASE("periodic along one axis only: a ball overlapping its image across x") {
  const double L = 2.0, R = 1.3, h = R - L / 2, rho = std::sqrt(R * R - L * L / 4);
  const auto f = one3({{0.4, 5.0, -3.0}}, R, {L, 1.0, 1.0}, {true, false, false});
  close(f.volume, 4 * pi * R * R * R / 3 - 2 * pi * h * h * (3 * R - h) / 3, 1e-11, "V");
  close(f.area, 4 * pi * R * R - 4 * pi * R * h, 1e-11, "A");
  close(f.mean_curvature, (4 * pi * R * R - 4 * pi * R * h) / R - pi * rho * 2 * std::asin(L / (2 * R)), 1e-11, "H");
  CHECK(f.euler == 0.0);  // a solid ring around the periodic direction
  const auto g = one2({{0.4, 5.0}}, R, {L, 1.0}, {true, false});
  const double t = std::acos(L / (2 * R));
  close(g.area, pi * R * R - 2 * (R * R * t - (L / 2) * R * std::sin(t)), 1e-11, "2D area");
  close(g.perimeter, 2 * pi * R - 4 * R * t, 1e-11, "2D perimeter");
  CHECK(g.euler == 0.0);  // a band around the cylinder
}

TEST_CASE("unequal radii (power diagram): analytic, boundary integration, equal-radius limit") {
  // two unequal balls: caps of heights h1, h2; one ball inside another
  const double r1 = 1, r2 = 0.5, d = 1.2;
  const auto f = union_of_balls_radii({{0, 0, 0}, {d, 0, 0}}, {r1, r2}, {1, 1, 1}, free3, {0.0})[0];
  const double h1 = (r2 - r1 + d) * (r2 + r1 - d) / (2 * d), h2 = (r1 - r2 + d) * (r1 + r2 - d) / (2 * d);
  const double aa = (d * d + r1 * r1 - r2 * r2) / (2 * d), rho = std::sqrt(r1 * r1 - aa * aa);
  const double th = std::acos((r1 * r1 + r2 * r2 - d * d) / (2 * r1 * r2));
  close(f.volume, 4 * pi / 3 * (r1 * r1 * r1 + r2 * r2 * r2) - pi * h1 * h1 * (3 * r1 - h1) / 3 - pi * h2 * h2 * (3 * r2 - h2) / 3,
        1e-11, "V");
  close(f.area, 4 * pi * (r1 * r1 + r2 * r2) - 2 * pi * (r1 * h1 + r2 * h2), 1e-11, "A");
  close(f.mean_curvature, (4 * pi * r1 * r1 - 2 * pi * r1 * h1) / r1 + (4 * pi * r2 * r2 - 2 * pi * r2 * h2) / r2 - th * pi * rho,
        1e-11, "H");
  CHECK(f.euler == 1.0);
  const auto g = union_of_balls_radii({{0, 0, 0}, {0.3, 0, 0}}, {1.0, 0.5}, {1, 1, 1}, free3, {0.0, 0.2})[1];
  close(g.volume, 4 * pi / 3 * 1.2 * 1.2 * 1.2, 1e-12, "contained V");
  close(g.mean_curvature, 4 * pi * 1.2, 1e-12, "contained H");
  CHECK(g.euler == 1.0);
  // random polydisperse clusters against boundary integration
  std::mt19937_64 gen(21);
  std::uniform_real_distribution<double> u(0, 2), ur(0.05, 0.5);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<std::array<double, 3>> c(7);
    std::vector<double> r(7);
    for (auto& p : c) p = {u(gen), u(gen), u(gen)};
    for (double& v : r) v = ur(gen);
    const double R = 0.2 + 0.15 * trial;
    const auto e = union_of_balls_radii(c, r, {1, 1, 1}, free3, {R})[0];
    std::vector<double> s(7);
    for (int i = 0; i < 7; ++i) s[i] = r[i] + R;
    const auto ref = mref::boundary_balls(c, 0, {0, 1, 2, 3, 4, 5, 6}, true, 1e-12, s);
    close(e.volume, ref.volume, 1e-10, "poly V");
    close(e.area, ref.area, 1e-10, "poly A");
    close(e.mean_curvature, ref.mean_curvature, 1e-10, "poly H");
  }
  // equal radii: the same as the Delaunay path, periodic, every radius up to filling
  std::uniform_real_distribution<double> u5(0, 5);
  std::vector<std::array<double, 3>> c(60);
  for (auto& p : c) p = {u5(gen), u5(gen), u5(gen)};
  const std::vector<double> radii{0.1, 0.4, 0.7, 1.0, 1.5, 3.0};
  std::vector<double> rr;
  for (double R : radii) rr.push_back(R + 0.25);
  const auto a = union_of_balls(c, {5, 5, 5}, per3, rr);
  const auto b = union_of_balls_radii(c, std::vector<double>(c.size(), 0.25), {5, 5, 5}, per3, radii);
  for (std::size_t i = 0; i < radii.size(); ++i) {
    close(b[i].volume, a[i].volume, 1e-11, "eq V");
    close(b[i].area, a[i].area, 1e-10, "eq A");
    close(b[i].mean_curvature, a[i].mean_curvature, 1e-10, "eq H");
    CHECK(b[i].euler == a[i].euler);
  }
}

TEST_CASE("2D unequal radii (power diagram): lens, hidden disc, boundary references, periodic, equal limit") {
  // two discs of radii r1, r2 at distance d: the union minus the two circular segments of the lens
  // (d2 < 0 for d = 0.6: the centre of the small disc lies outside its own power cell)
  const double r1 = 1.0, r2 = 0.5;
  for (double d : {0.6, 0.9, 1.2, 1.45}) {
    const auto f = union_of_discs_radii({{0.3, -0.2}, {0.3 + 0.8 * d, -0.2 + 0.6 * d}}, {r1, r2}, {1, 1}, free2, {0.0})[0];
    const double d1 = (d * d + r1 * r1 - r2 * r2) / (2 * d), d2 = d - d1;
    const double t1 = std::acos(d1 / r1), t2 = std::acos(d2 / r2);
    const double lens = r1 * r1 * t1 - d1 * std::sqrt(r1 * r1 - d1 * d1) + r2 * r2 * t2 - d2 * std::sqrt(r2 * r2 - d2 * d2);
    INFO("d = " << d);
    close(f.area, pi * (r1 * r1 + r2 * r2) - lens, 1e-11, "lens area");
    close(f.perimeter, 2 * pi * (r1 + r2) - 2 * r1 * t1 - 2 * r2 * t2, 1e-11, "lens perimeter");
    CHECK(f.euler == 1.0);
  }
  // a disc inside another (hidden by the regular triangulation), and the same at R = 0.2
  const auto h = union_of_discs_radii({{0, 0}, {0.3, 0}}, {1.0, 0.5}, {1, 1}, free2, {0.0, 0.2});
  close(h[0].area, pi, 1e-12, "contained area");
  close(h[1].area, pi * 1.44, 1e-12, "contained area R = 0.2");
  close(h[1].perimeter, 2 * pi * 1.2, 1e-12, "contained perimeter");
  CHECK(h[0].euler == 1.0);
  CHECK(h[1].euler == 1.0);
  // separate discs; a ring of 8 alternating discs around a hole (chi = 0); closed at larger R
  {
    std::vector<std::array<double, 2>> c;
    std::vector<double> r;
    for (int k = 0; k < 8; ++k) {
      c.push_back({2 * std::cos(k * pi / 4), 2 * std::sin(k * pi / 4)});
      r.push_back(k % 2 ? 0.5 : 0.8);
    }
    // neighbours 1.531 apart; 0.5 + 0.8 = 1.3 < 1.531 (separate); at R = 0.2: 1.7 > 1.531
    const auto g = union_of_discs_radii(c, r, {1, 1}, free2, {0.0, 0.2, 1.5});
    CHECK(g[0].euler == 8.0);
    CHECK(g[1].euler == 0.0);
    CHECK(g[2].euler == 1.0);  // the hole (inradius 2 - ...) is filled by discs of radius >= 2.0
    for (int q = 0; q < 3; ++q) {
      std::vector<double> s;
      for (double v : r) s.push_back(v + std::array<double, 3>{0.0, 0.2, 1.5}[q]);
      const auto ref = mref::boundary_discs_radii(c, s, {0, 1, 2, 3, 4, 5, 6, 7});
      close(g[q].area, ref.area, 1e-11, "ring area");
      close(g[q].perimeter, ref.perimeter, 1e-11, "ring perimeter");
      close(ref.euler, g[q].euler, 1e-9, "ring chi (Gauss-Bonnet)");
    }
  }
  // three discs, and random polydisperse clusters: exposed arcs (perimeter, Green area,
  // Gauss-Bonnet chi) and the independent sweep quadrature of the area
  std::mt19937_64 gen(31);
  std::uniform_real_distribution<double> u(0, 2), ur(0.05, 0.6);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = trial == 0 ? 3 : 25;
    std::vector<std::array<double, 2>> c(n);
    std::vector<double> r(n);
    for (auto& p : c) p = {u(gen), u(gen)};
    for (double& v : r) v = trial == 0 ? 0.3 + 0.3 * u(gen) : ur(gen);
    const std::vector<double> radii{0.0, 0.05, 0.15, 0.3};
    const auto e = union_of_discs_radii(c, r, {1, 1}, free2, radii);
    for (std::size_t q = 0; q < radii.size(); ++q) {
      std::vector<double> s(n);
      std::vector<int> own(n);
      for (int i = 0; i < n; ++i) {
        s[i] = r[i] + radii[q];
        own[i] = i;
      }
      const auto ref = mref::boundary_discs_radii(c, s, own);
      const double sw = mref::sweep_area_discs(c, s, -2, 4, -2, 4);
      INFO("trial " << trial << " R = " << radii[q]);
      close(e[q].area, ref.area, 1e-10, "poly area (Green)");
      close(e[q].area, sw, 1e-9, "poly area (sweep)");
      close(e[q].perimeter, ref.perimeter, 1e-10, "poly perimeter");
      CHECK(std::fabs(ref.euler - std::round(ref.euler)) < 1e-8);
      CHECK(e[q].euler == std::round(ref.euler));
    }
  }
  // periodic: polydisperse discs in a periodic square, up to filling, against the references
  // applied to the originals plus their images (sweep area clipped to the box)
  {
    const double L = 3.0;
    std::uniform_real_distribution<double> uL(0, L);
    std::vector<std::array<double, 2>> c(20);
    std::vector<double> r(20);
    for (auto& p : c) p = {uL(gen), uL(gen)};
    for (double& v : r) v = ur(gen);
    const std::vector<double> radii{0.0, 0.1, 0.3, 0.5, 0.8};
    const auto e = union_of_discs_radii(c, r, {L, L}, per2, radii);
    std::vector<std::array<double, 2>> img;
    std::vector<int> own;
    for (int sx = -1; sx <= 1; ++sx)
      for (int sy = -1; sy <= 1; ++sy)
        for (std::size_t i = 0; i < c.size(); ++i) {
          if (sx == 0 && sy == 0) own.push_back(static_cast<int>(img.size()));
          img.push_back({c[i][0] + sx * L, c[i][1] + sy * L});
        }
    for (std::size_t q = 0; q < radii.size(); ++q) {
      std::vector<double> s;
      for (int k = 0; k < 9; ++k)
        for (double v : r) s.push_back(v + radii[q]);
      const auto ref = mref::boundary_discs_radii(img, s, own);
      INFO("periodic R = " << radii[q]);
      close(e[q].area, mref::sweep_area_discs(img, s, 0, L, 0, L), 1e-9, "periodic area (sweep)");
      close(e[q].perimeter, ref.perimeter, 1e-10, "periodic perimeter");
      CHECK(e[q].euler == std::round(ref.euler));
      CHECK(std::fabs(ref.euler - std::round(ref.euler)) < 1e-8);
    }
    // filled torus
    const auto full = union_of_discs_radii(c, r, {L, L}, per2, {3.0})[0];
    close(full.area, L * L, 1e-11, "filled area");
    CHECK(std::fabs(full.perimeter) < 1e-9);
    CHECK(full.euler == 0.0);
    // equal radii: the same as the Delaunay path
    const std::vector<double> rad_eq(c.size(), 0.25);
    const auto a = union_of_discs(c, {L, L}, per2, {0.35, 0.55, 0.75, 1.05, 3.25});
    const auto b = union_of_discs_radii(c, rad_eq, {L, L}, per2, {0.1, 0.3, 0.5, 0.8, 3.0});
    for (std::size_t i = 0; i < a.size(); ++i) {
      close(b[i].area, a[i].area, 1e-11, "eq area");
      close(b[i].perimeter, a[i].perimeter, 1e-10, "eq perimeter");
      CHECK(b[i].euler == a[i].euler);
    }
  }
}
