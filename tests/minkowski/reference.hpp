// Independent reference implementations for the minkowski tests (not the Voronoi/alpha method):
//  - boundary_balls: the union of equal balls by integrating over every sphere the part that no
//    other ball covers (in polar coordinates: for each polar angle theta the covered azimuth
//    intervals are closed-form, their complement is integrated analytically in phi, and theta by
//    tanh-sinh quadrature between the polar angles where the integrand has kinks: the extreme
//    latitudes of every covered cap and the crossings of two cap boundaries). Area = sum of exposed areas; volume by the divergence theorem
//    V = 1/3 sum_i int_exposed (R + c_i . n) dA; H = A / R - 1/2 sum_ij theta_ij L_ij with the
//    exposed length L_ij of each intersection circle (closed-form arcs).
//  - boundary_discs: the union of equal discs from its exposed arcs (closed form): perimeter and,
//    by Green's theorem, area.
//  - voxel_volume / voxel_area: counting grid points (cell centres) inside the union.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <boost/math/quadrature/tanh_sinh.hpp>

namespace mref {

constexpr double pi = 3.14159265358979323846;
using P3 = std::array<double, 3>;
using P2 = std::array<double, 2>;

// Complement in [0, 2 pi) of a union of arcs given as (centre, half width), half width in (0, pi].
// Returns the exposed intervals [a, b] with 0 <= a < b <= 2 pi.
inline std::vector<std::pair<double, double>> exposed(std::vector<std::pair<double, double>> arcs) {
  std::vector<std::pair<double, double>> iv;
  for (auto [c, w] : arcs) {
    if (w >= pi) return {};
    if (w <= 0) continue;
    double a = std::fmod(c - w, 2 * pi);
    if (a < 0) a += 2 * pi;
    const double b = a + 2 * w;
    if (b <= 2 * pi) {
      iv.emplace_back(a, b);
    } else {
      iv.emplace_back(a, 2 * pi);
      iv.emplace_back(0.0, b - 2 * pi);
    }
  }
  std::sort(iv.begin(), iv.end());
  std::vector<std::pair<double, double>> out;
  double cur = 0;
  for (auto [a, b] : iv) {
    if (a > cur) out.emplace_back(cur, a);
    cur = std::max(cur, b);
  }
  if (cur < 2 * pi) out.emplace_back(cur, 2 * pi);
  return out;
}

struct Balls {
  double volume = 0, area = 0, mean_curvature = 0;
};

// own: indices of the spheres whose exposed parts are summed (all of them in free space; the
// originals in a periodic box, with `c` holding the originals and their images).
// rad: per-ball radii (empty: all R)
inline Balls boundary_balls(const std::vector<P3>& c, double R0, const std::vector<int>& own, bool volume = true,
                            double tol = 1e-12, const std::vector<double>& rad = {}) {
  Balls out;
  auto Rof = [&](std::size_t j) { return rad.empty() ? R0 : rad[j]; };
  for (int i : own) {
    const P3 ci = c[i];
    const double R = Rof(static_cast<std::size_t>(i));
    std::vector<P3> d;
    std::vector<double> kap;  // cap of ball j on sphere i: n . d > kap = (|d|^2 + R^2 - Rj^2) / 2R
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (static_cast<int>(j) == i) continue;
      const P3 dj{c[j][0] - ci[0], c[j][1] - ci[1], c[j][2] - ci[2]};
      const double dd = dj[0] * dj[0] + dj[1] * dj[1] + dj[2] * dj[2];
      const double Rj = Rof(j);
      if (dd < (R + Rj) * (R + Rj)) {
        d.push_back(dj);
        kap.push_back((dd + R * R - Rj * Rj) / (2 * R));
      }
    }
    // breakpoints in theta: extreme latitudes of every cap, crossings of two cap boundaries
    std::vector<double> br{0.0, pi};
    std::vector<P3> dir;
    std::vector<double> cb;
    for (std::size_t q = 0; q < d.size(); ++q) {
      const P3& dj = d[q];
      const double dn = std::sqrt(dj[0] * dj[0] + dj[1] * dj[1] + dj[2] * dj[2]);
      if (dn == 0) continue;
      const P3 u{dj[0] / dn, dj[1] / dn, dj[2] / dn};
      const double cbq = kap[q] / dn;
      if (cbq >= 1 || cbq <= -1) continue;  // no cap boundary on this sphere
      const double beta = std::acos(cbq), thd = std::acos(std::max(-1.0, std::min(1.0, u[2])));
      br.push_back(std::fabs(thd - beta));  // a cap around a pole covers whole latitude circles
      br.push_back(thd + beta <= pi ? thd + beta : 2 * pi - thd - beta);
      dir.push_back(u);
      cb.push_back(cbq);
    }
    for (std::size_t a = 0; a < dir.size(); ++a)
      for (std::size_t b = a + 1; b < dir.size(); ++b) {
        // n = x u_a + y u_b + t (u_a x u_b), n.u_a = cb_a, n.u_b = cb_b, |n| = 1
        const P3& ua = dir[a];
        const P3& ub = dir[b];
        const double g = ua[0] * ub[0] + ua[1] * ub[1] + ua[2] * ub[2];
        if (1 - g * g < 1e-14) continue;
        const double x = (cb[a] - g * cb[b]) / (1 - g * g), y = (cb[b] - g * cb[a]) / (1 - g * g);
        const P3 w{ua[1] * ub[2] - ua[2] * ub[1], ua[2] * ub[0] - ua[0] * ub[2], ua[0] * ub[1] - ua[1] * ub[0]};
        const double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        const double n2 = x * x + y * y + 2 * x * y * g;
        if (n2 > 1) continue;
        const double t = std::sqrt((1 - n2) / ww);
        for (double sg : {-1.0, 1.0}) {
          const double nz = x * ua[2] + y * ub[2] + sg * t * w[2];
          br.push_back(std::acos(std::max(-1.0, std::min(1.0, nz))));
        }
      }
    std::sort(br.begin(), br.end());
    auto integrate = [&](auto&& f) {
      boost::math::quadrature::tanh_sinh<double> ts;
      double s = 0;
      for (std::size_t k = 0; k + 1 < br.size(); ++k)
        if (br[k + 1] - br[k] > 1e-15) s += ts.integrate(f, br[k], br[k + 1], tol);
      return s;
    };
    // integrand over theta: the exposed azimuth intervals
    auto intervals = [&](double th) {
      const double st = std::sin(th), ct = std::cos(th);
      std::vector<std::pair<double, double>> arcs;
      for (std::size_t q = 0; q < d.size(); ++q) {
        const P3& dj = d[q];
        const double rho = std::hypot(dj[0], dj[1]) * st;
        const double rhs = kap[q] - ct * dj[2];
        if (rho <= 1e-300) {
          if (rhs < 0) arcs.emplace_back(0.0, pi);
          continue;
        }
        const double k = rhs / rho;
        if (k >= 1) continue;
        const double w = k <= -1 ? pi : std::acos(k);
        arcs.emplace_back(std::atan2(dj[1], dj[0]), w);
      }
      return exposed(arcs);
    };
    auto fa = [&](double th) {
      double m = 0;
      for (auto [a, b] : intervals(th)) m += b - a;
      return R * R * std::sin(th) * m;
    };
    const double A = integrate(fa);
    out.area += A;
    if (volume) {
      auto fv = [&](double th) {
        const double st = std::sin(th), ct = std::cos(th);
        double s = 0;
        for (auto [a, b] : intervals(th))
          s += (R + ci[2] * ct) * (b - a) + ci[0] * st * (std::sin(b) - std::sin(a)) +
               ci[1] * st * (std::cos(a) - std::cos(b));
        return R * R * st * s / 3.0;
      };
      out.volume += integrate(fv);
    }
    // circles S_i ∩ S_j: exposed length outside every other ball (each pair once from i < j, or
    // half from each side when `own` is a subset)
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (static_cast<int>(j) == i) continue;
      const bool j_own = std::find(own.begin(), own.end(), static_cast<int>(j)) != own.end();
      if (j_own && static_cast<int>(j) < i) continue;
      const double weight = j_own ? 1.0 : 0.5;
      const P3 dj{c[j][0] - ci[0], c[j][1] - ci[1], c[j][2] - ci[2]};
      const double dn = std::sqrt(dj[0] * dj[0] + dj[1] * dj[1] + dj[2] * dj[2]);
      const double Rj = Rof(j);
      if (dn >= R + Rj || dn == 0 || dn <= std::fabs(R - Rj)) continue;
      const double aa = (dn * dn + R * R - Rj * Rj) / (2 * dn);
      const P3 n{dj[0] / dn, dj[1] / dn, dj[2] / dn};
      const P3 m{ci[0] + aa * n[0], ci[1] + aa * n[1], ci[2] + aa * n[2]};
      const double rho = std::sqrt(R * R - aa * aa);
      P3 t = std::fabs(n[0]) < 0.9 ? P3{1, 0, 0} : P3{0, 1, 0};
      const double tn = t[0] * n[0] + t[1] * n[1] + t[2] * n[2];
      P3 e1{t[0] - tn * n[0], t[1] - tn * n[1], t[2] - tn * n[2]};
      const double e1n = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
      for (double& v : e1) v /= e1n;
      const P3 e2{n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2], n[0] * e1[1] - n[1] * e1[0]};
      std::vector<std::pair<double, double>> arcs;
      for (std::size_t k = 0; k < c.size(); ++k) {
        if (k == j || static_cast<int>(k) == i) continue;
        const P3 w{m[0] - c[k][0], m[1] - c[k][1], m[2] - c[k][2]};
        const double ww = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        const double w1 = w[0] * e1[0] + w[1] * e1[1] + w[2] * e1[2], w2 = w[0] * e2[0] + w[1] * e2[1] + w[2] * e2[2];
        const double q = std::hypot(w1, w2);
        const double rhs = (Rof(k) * Rof(k) - ww - rho * rho) / (2 * rho);
        if (q <= 1e-300) {
          if (rhs > 0) arcs.emplace_back(0.0, pi);
          continue;
        }
        const double k2 = rhs / q;  // covered where cos(psi - psi_w) < k2
        if (k2 <= -1) continue;
        if (k2 >= 1) {
          arcs.emplace_back(0.0, pi);
          continue;
        }
        arcs.emplace_back(std::atan2(w2, w1) + pi, pi - std::acos(k2));
      }
      double len = 0;
      for (auto [a, b] : exposed(arcs)) len += rho * (b - a);
      out.mean_curvature -= weight * 0.5 * std::acos(std::max(-1.0, std::min(1.0, (R * R + Rj * Rj - dn * dn) / (2 * R * Rj)))) * len;
    }
    out.mean_curvature += A / R;
  }
  return out;
}

struct Discs {
  double area = 0, perimeter = 0;
};
inline Discs boundary_discs(const std::vector<P2>& c, double R) {
  Discs out;
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::vector<std::pair<double, double>> arcs;
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (j == i) continue;
      const double dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], dn = std::hypot(dx, dy);
      if (dn >= 2 * R) continue;
      arcs.emplace_back(std::atan2(dy, dx), std::acos(dn / (2 * R)));
    }
    for (auto [a, b] : exposed(arcs)) {
      out.perimeter += R * (b - a);
      out.area += 0.5 * (R * R * (b - a) + R * (c[i][0] * (std::sin(b) - std::sin(a)) + c[i][1] * (std::cos(a) - std::cos(b))));
    }
  }
  return out;
}

// Fraction of the grid points (cell centres of an n^D grid over the box) inside the union, times
// the box volume; periodic in every axis.
inline double voxel_volume(const std::vector<P3>& c, const P3& L, double R, int n) {
  const double h[3] = {L[0] / n, L[1] / n, L[2] / n};
  std::vector<unsigned char> in(static_cast<std::size_t>(n) * n * n, 0);
  for (const P3& p : c) {
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = static_cast<int>(std::floor((p[k] - R) / h[k] - 0.5)) - 1;
      hi[k] = static_cast<int>(std::ceil((p[k] + R) / h[k] - 0.5)) + 1;
    }
    for (int a = lo[0]; a <= hi[0]; ++a)
      for (int b = lo[1]; b <= hi[1]; ++b)
        for (int e = lo[2]; e <= hi[2]; ++e) {
          const double dx = (a + 0.5) * h[0] - p[0], dy = (b + 0.5) * h[1] - p[1], dz = (e + 0.5) * h[2] - p[2];
          if (dx * dx + dy * dy + dz * dz > R * R) continue;
          const int ia = ((a % n) + n) % n, ib = ((b % n) + n) % n, ie = ((e % n) + n) % n;
          in[(static_cast<std::size_t>(ia) * n + ib) * n + ie] = 1;
        }
  }
  std::size_t cnt = 0;
  for (unsigned char v : in) cnt += v;
  return static_cast<double>(cnt) / (static_cast<double>(n) * n * n) * L[0] * L[1] * L[2];
}

}  // namespace mref
