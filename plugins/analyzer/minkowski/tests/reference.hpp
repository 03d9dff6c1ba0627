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

namespace mref {

// Union of discs of per-disc radii rad[i] (closed-form exposed arcs, independent of the power
// diagram): perimeter = sum of the exposed arcs of the circles in `own`; area by Green's theorem
// (free space only: own = all); Euler characteristic by Gauss-Bonnet, 2 pi chi = sum of the
// exposed arc angles - sum over the boundary corners (intersection points of two circles not
// inside any other disc) of the angle between the two outward normals. With periodic images in
// `c` and own = the originals, perimeter and chi are those of the union in the torus (each corner
// is seen from both of its circles: weight 1/2).
struct DiscsR {
  double area = 0, perimeter = 0, euler = 0;
};
inline DiscsR boundary_discs_radii(const std::vector<P2>& c, const std::vector<double>& rad, const std::vector<int>& own) {
  DiscsR out;
  double turn = 0;
  for (int i : own) {
    const double si = rad[i];
    std::vector<std::pair<double, double>> arcs;
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (static_cast<int>(j) == i) continue;
      const double dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], dn = std::hypot(dx, dy);
      if (dn == 0) {
        if (rad[j] > si) arcs.emplace_back(0.0, pi);
        continue;
      }
      const double k = (si * si + dn * dn - rad[j] * rad[j]) / (2 * si * dn);  // covered where cos > k
      if (k >= 1) continue;
      arcs.emplace_back(std::atan2(dy, dx), k <= -1 ? pi : std::acos(k));
    }
    for (auto [a, b] : exposed(arcs)) {
      turn += b - a;
      out.perimeter += si * (b - a);
      out.area += 0.5 * (si * si * (b - a) + si * (c[i][0] * (std::sin(b) - std::sin(a)) + c[i][1] * (std::cos(a) - std::cos(b))));
    }
    // corners on circle i
    for (std::size_t j = 0; j < c.size(); ++j) {
      if (static_cast<int>(j) == i) continue;
      const double sj = rad[j];
      const double dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], dn = std::hypot(dx, dy);
      if (!(dn < si + sj) || !(dn > std::fabs(si - sj))) continue;
      const double a = (dn * dn + si * si - sj * sj) / (2 * dn), h = std::sqrt(std::max(0.0, si * si - a * a));
      const double ex = dx / dn, ey = dy / dn;
      const double th = std::acos(std::max(-1.0, std::min(1.0, (si * si + sj * sj - dn * dn) / (2 * si * sj))));
      for (double sg : {-1.0, 1.0}) {
        const double px = c[i][0] + a * ex - sg * h * ey, py = c[i][1] + a * ey + sg * h * ex;
        bool covered = false;
        for (std::size_t k = 0; k < c.size() && !covered; ++k) {
          if (static_cast<int>(k) == i || k == j) continue;
          covered = std::hypot(px - c[k][0], py - c[k][1]) < rad[k];
        }
        if (!covered) turn -= 0.5 * th;
      }
    }
  }
  out.euler = turn / (2 * pi);
  return out;
}

// Area of the union of discs inside the rectangle [x0, x1] x [y0, y1] by quadrature over x of the
// length of the union of the y-intervals (tanh-sinh between the kinks: disc extremes, circle
// crossings, circles meeting the clip lines). With the periodic images of a torus in `c` and the
// rectangle = the box this is the area in the torus.
inline double sweep_area_discs(const std::vector<P2>& c, const std::vector<double>& rad, double x0, double x1, double y0,
                               double y1, double tol = 1e-13) {
  std::vector<double> br{x0, x1};
  auto addbr = [&](double x) {
    if (x > x0 && x < x1) br.push_back(x);
  };
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double s = rad[i];
    addbr(c[i][0] - s);
    addbr(c[i][0] + s);
    for (double yl : {y0, y1}) {
      const double dy = yl - c[i][1];
      if (std::fabs(dy) < s) {
        const double w = std::sqrt(s * s - dy * dy);
        addbr(c[i][0] - w);
        addbr(c[i][0] + w);
      }
    }
    for (std::size_t j = i + 1; j < c.size(); ++j) {
      const double dx = c[j][0] - c[i][0], dy = c[j][1] - c[i][1], dn = std::hypot(dx, dy);
      if (!(dn < s + rad[j]) || !(dn > std::fabs(s - rad[j]))) continue;
      const double a = (dn * dn + s * s - rad[j] * rad[j]) / (2 * dn), h = std::sqrt(std::max(0.0, s * s - a * a));
      addbr(c[i][0] + a * dx / dn - h * dy / dn);
      addbr(c[i][0] + a * dx / dn + h * dy / dn);
    }
  }
  std::sort(br.begin(), br.end());
  auto len = [&](double x) {
    std::vector<std::pair<double, double>> iv;
    for (std::size_t i = 0; i < c.size(); ++i) {
      const double dx = x - c[i][0];
      if (std::fabs(dx) >= rad[i]) continue;
      const double w = std::sqrt(rad[i] * rad[i] - dx * dx);
      const double a = std::max(y0, c[i][1] - w), b = std::min(y1, c[i][1] + w);
      if (b > a) iv.emplace_back(a, b);
    }
    std::sort(iv.begin(), iv.end());
    double total = 0, cur_a = 0, cur_b = -1e300;
    for (auto [a, b] : iv) {
      if (a > cur_b) {
        if (cur_b > cur_a) total += cur_b - cur_a;
        cur_a = a;
        cur_b = b;
      } else {
        cur_b = std::max(cur_b, b);
      }
    }
    if (cur_b > cur_a) total += cur_b - cur_a;
    return total;
  };
  boost::math::quadrature::tanh_sinh<double> ts;
  double s = 0;
  for (std::size_t k = 0; k + 1 < br.size(); ++k)
    if (br[k + 1] - br[k] > 1e-15) s += ts.integrate(len, br[k], br[k + 1], tol);
  return s;
}

}  // namespace mref

namespace mref {

// ---- voxel (pixel) estimators of all functionals ------------------------------------------
// The union is digitised on a grid (a voxel is "in" when its centre is in the union: what the
// thesis' program did); the functionals are then estimated from the binary image alone:
//  - volume / area: count x h^D;
//  - Euler characteristic: exact combinatorial count over a cubical complex (voxel_euler: the
//    6-connected digitised set, 2D 4-connected, by default). In a periodic box the complex lives
//    in the torus (the filled torus has chi = 0);
//  - surface area (2D perimeter): Cauchy-Crofton from the in/out transitions between neighbouring
//    voxels along the grid axes: the number of transitions along axis d times h^(D-1) estimates
//    the integral over the boundary of |n_d|, and E_u |n . u| = 1/2 (3D), 2/pi (2D) over
//    isotropic directions, so A = 2 <...>_u, P = (pi/2) <...>_u;
//  - integral mean curvature (3D): Crofton for the mean width, H = 2 pi <int chi(K ∩ plane_{u,t})
//    dt>_u (additive and motion invariant, exact for balls), with chi of every grid layer
//    perpendicular to the axis (the 2D pixel count above) times h.
// Along the grid axes only, the surface and curvature estimators converge (h -> 0) to the
// directional quantities, not to the isotropic ones; in free space the caller rotates the point
// set (digitise_free takes a rotation) and averages over rotations, which removes that bias up to
// the spread over the directions (docs/minkowski.md: voxel reference).
template <int D>
struct Image {
  std::array<int, D> n{};
  std::array<double, D> h{};
  bool periodic = false;
  std::vector<unsigned char> v;
  std::size_t idx(const std::array<int, D>& i) const {
    std::size_t k = 0;
    for (int d = 0; d < D; ++d) k = k * static_cast<std::size_t>(n[d]) + static_cast<std::size_t>(i[d]);
    return k;
  }
  // value at a voxel index (wrapped in a periodic box, 0 outside in free space)
  unsigned char get(std::array<int, D> i) const {
    for (int d = 0; d < D; ++d) {
      if (i[d] < 0 || i[d] >= n[d]) {
        if (!periodic) return 0;
        i[d] = ((i[d] % n[d]) + n[d]) % n[d];
      }
    }
    return v[idx(i)];
  }
};

// grid of n^D voxels over a periodic box [0, L)
template <int D>
Image<D> digitise_periodic(const std::vector<std::array<double, D>>& c, const std::vector<double>& rad,
                           const std::array<double, D>& L, int n) {
  Image<D> im;
  im.periodic = true;
  std::size_t tot = 1;
  for (int d = 0; d < D; ++d) {
    im.n[d] = n;
    im.h[d] = L[d] / n;
    tot *= static_cast<std::size_t>(n);
  }
  im.v.assign(tot, 0);
  for (std::size_t p = 0; p < c.size(); ++p) {
    const double R = rad[p];
    std::array<int, D> lo, hi, i;
    for (int d = 0; d < D; ++d) {
      lo[d] = static_cast<int>(std::floor((c[p][d] - R) / im.h[d] - 0.5)) - 1;
      hi[d] = static_cast<int>(std::ceil((c[p][d] + R) / im.h[d] - 0.5)) + 1;
      i[d] = lo[d];
    }
    for (;;) {
      double r2 = 0;
      for (int d = 0; d < D; ++d) {
        const double x = (i[d] + 0.5) * im.h[d] - c[p][d];
        r2 += x * x;
      }
      if (r2 <= R * R) {
        std::array<int, D> w;
        for (int d = 0; d < D; ++d) w[d] = ((i[d] % n) + n) % n;
        im.v[im.idx(w)] = 1;
      }
      int d = D - 1;
      while (d >= 0 && ++i[d] > hi[d]) {
        i[d] = lo[d];
        --d;
      }
      if (d < 0) break;
    }
  }
  return im;
}

// free space: grid of spacing h over the bounding box of the balls (plus a margin), after
// rotating the centres by the orthogonal matrix Q (row-major D x D)
template <int D>
Image<D> digitise_free(std::vector<std::array<double, D>> c, const std::vector<double>& rad, double h,
                       const std::array<double, D * D>& Q) {
  for (auto& p : c) {
    std::array<double, D> q{};
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) q[a] += Q[a * D + b] * p[b];
    p = q;
  }
  std::array<double, D> lo, hi;
  lo.fill(1e300);
  hi.fill(-1e300);
  for (std::size_t p = 0; p < c.size(); ++p)
    for (int d = 0; d < D; ++d) {
      lo[d] = std::min(lo[d], c[p][d] - rad[p]);
      hi[d] = std::max(hi[d], c[p][d] + rad[p]);
    }
  std::vector<std::array<double, D>> s(c.size());
  std::array<double, D> L;
  for (int d = 0; d < D; ++d) {
    lo[d] -= 2 * h;
    L[d] = std::ceil((hi[d] + 2 * h - lo[d]) / h) * h;
  }
  for (std::size_t p = 0; p < c.size(); ++p)
    for (int d = 0; d < D; ++d) s[p][d] = c[p][d] - lo[d];
  // a "periodic" digitisation of a box with empty margins is the free one
  Image<D> im;
  im.periodic = false;
  std::size_t tot = 1;
  for (int d = 0; d < D; ++d) {
    im.n[d] = static_cast<int>(std::lround(L[d] / h));
    im.h[d] = h;
    tot *= static_cast<std::size_t>(im.n[d]);
  }
  im.v.assign(tot, 0);
  for (std::size_t p = 0; p < s.size(); ++p) {
    const double R = rad[p];
    std::array<int, D> a, b, i;
    for (int d = 0; d < D; ++d) {
      a[d] = std::max(0, static_cast<int>(std::floor((s[p][d] - R) / h - 0.5)) - 1);
      b[d] = std::min(im.n[d] - 1, static_cast<int>(std::ceil((s[p][d] + R) / h - 0.5)) + 1);
      i[d] = a[d];
    }
    for (;;) {
      double r2 = 0;
      for (int d = 0; d < D; ++d) {
        const double x = (i[d] + 0.5) * h - s[p][d];
        r2 += x * x;
      }
      if (r2 <= R * R) im.v[im.idx(i)] = 1;
      int d = D - 1;
      while (d >= 0 && ++i[d] > b[d]) {
        i[d] = a[d];
        --d;
      }
      if (d < 0) break;
    }
  }
  return im;
}

// Euler characteristic of the digitised set. six_connected (the default, 2D: 4-connected): the
// voxels are the vertices of a complex whose k-cells are the 2^k blocks of voxels that are all
// in (chi = #voxels - #adjacent pairs + #2x2 squares - #2x2x2 cubes); this is the right choice
// for unions of balls, whose complement has wedges at the concave edges where the balls meet:
// with 26-connected voxels (the union of the closed cubes) a thin background wedge breaks into
// isolated voxels near its apex at every grid spacing (the wedge is scale invariant), and those
// count as spurious holes. six_connected = false: the union of the closed voxels (a k-cell of
// the grid belongs to it when any voxel incident to it is in).
template <int D>
long voxel_euler(const Image<D>& im, bool six_connected = true) {
  long chi = 0;
  for (int t = 0; t < (1 << D); ++t) {  // bit d set: the grid cell spans voxel i_d along axis d
    int dim = 0;
    std::array<int, D> top;
    for (int d = 0; d < D; ++d) {
      const bool span = (t >> d) & 1;
      dim += span;
      top[d] = span || im.periodic ? im.n[d] : im.n[d] + 1;
    }
    // the grid cell of dimension dim is dual to a block of 2^(D - dim) voxels
    const long sign = (six_connected ? D - dim : dim) % 2 ? -1 : 1;
    std::array<int, D> i{};
    for (;;) {
      // incident voxels: offsets -1, 0 along the axes the cell does not span
      bool any = false, all = true;
      for (int o = 0; o < (1 << D); ++o) {
        if (o & t) continue;  // no offset along spanned axes
        std::array<int, D> j = i;
        for (int d = 0; d < D; ++d) j[d] -= (o >> d) & 1;
        const bool in = im.get(j) != 0;
        any = any || in;
        all = all && in;
      }
      chi += (six_connected ? all : any) ? sign : 0;
      int d = D - 1;
      while (d >= 0 && ++i[d] >= top[d]) {
        i[d] = 0;
        --d;
      }
      if (d < 0) break;
    }
  }
  return chi;
}

// Morphological closing (dilation, then erosion) with the digital ball of radius rho voxels
// (offsets o with |o| <= rho). Used before counting chi (and the slices for H): it fills the
// background wedges narrower than ~2 rho voxels at the concave edges where two balls meet (whose
// digitisation is a dotted line of isolated background voxels: spurious holes / cavities at
// every grid spacing), and changes the topology otherwise only for holes smaller than ~2 rho h
// and gaps narrower than ~2 rho h, which vanish as h -> 0 for a fixed configuration.
template <int D>
Image<D> voxel_closing(const Image<D>& im, int rho) {
  std::vector<std::array<int, D>> off;
  std::array<int, D> o;
  o.fill(-rho);
  for (;;) {
    int r2 = 0;
    for (int d = 0; d < D; ++d) r2 += o[d] * o[d];
    if (r2 <= rho * rho) off.push_back(o);
    int d = D - 1;
    while (d >= 0 && ++o[d] > rho) {
      o[d] = -rho;
      --d;
    }
    if (d < 0) break;
  }
  auto pass = [&](const Image<D>& in, bool dilate) {
    Image<D> out = in;
    std::array<int, D> i{};
    for (;;) {
      bool v = !dilate;
      for (const auto& q : off) {
        std::array<int, D> j;
        for (int d = 0; d < D; ++d) j[d] = i[d] + q[d];
        const bool x = in.get(j) != 0;
        if (dilate && x) {
          v = true;
          break;
        }
        if (!dilate && !x) {
          v = false;
          break;
        }
      }
      out.v[in.idx(i)] = v;
      int d = D - 1;
      while (d >= 0 && ++i[d] >= in.n[d]) {
        i[d] = 0;
        --d;
      }
      if (d < 0) break;
    }
    return out;
  };
  return pass(pass(im, true), false);
}

// in/out transitions between neighbouring voxels along axis d (free space: with the empty outside)
template <int D>
long voxel_transitions(const Image<D>& im, int axis) {
  long cnt = 0;
  std::array<int, D> i{};
  for (int d = 0; d < D; ++d) i[d] = (d == axis && !im.periodic) ? -1 : 0;
  for (;;) {
    std::array<int, D> j = i;
    ++j[axis];
    cnt += im.get(i) != im.get(j);
    int d = D - 1;
    while (d >= 0 && ++i[d] >= im.n[d]) {
      i[d] = (d == axis && !im.periodic) ? -1 : 0;
      --d;
    }
    if (d < 0) break;
  }
  return cnt;
}

struct Voxel3 {
  double volume = 0, area = 0, mean_curvature = 0, euler = 0;
};
struct Voxel2 {
  double area = 0, perimeter = 0, euler = 0;
};

// closing: radius (voxels) of the closing applied before counting chi and the slices (0: none)
inline Voxel2 voxel_functionals(const Image<2>& im, int closing = 1) {
  Voxel2 o;
  std::size_t cnt = 0;
  for (unsigned char x : im.v) cnt += x;
  o.area = static_cast<double>(cnt) * im.h[0] * im.h[1];
  o.perimeter = pi / 4 * (voxel_transitions(im, 0) * im.h[1] + voxel_transitions(im, 1) * im.h[0]);
  o.euler = static_cast<double>(voxel_euler(closing > 0 ? voxel_closing(im, closing) : im));
  return o;
}

// with_euler / with_curvature: the cubical count and the slices cost O(n^3) each
inline Voxel3 voxel_functionals(const Image<3>& im0, bool with_euler = true, bool with_curvature = true, int closing = 1) {
  const Image<3>& im = im0;
  const Image<3> cl = closing > 0 && (with_euler || with_curvature) ? voxel_closing(im0, closing) : Image<3>{};
  Voxel3 o;
  std::size_t cnt = 0;
  for (unsigned char x : im.v) cnt += x;
  o.volume = static_cast<double>(cnt) * im.h[0] * im.h[1] * im.h[2];
  double a = 0;
  for (int d = 0; d < 3; ++d) a += voxel_transitions(im, d) * im.h[(d + 1) % 3] * im.h[(d + 2) % 3];
  o.area = 2.0 / 3.0 * a;
  if (with_euler) o.euler = static_cast<double>(voxel_euler(closing > 0 ? cl : im));
  if (with_curvature) {
    double w = 0;
    for (int d = 0; d < 3; ++d) {
      const int p = (d + 1) % 3, q = (d + 2) % 3;
      Image<2> s;
      s.periodic = im.periodic;
      s.n = {im.n[p], im.n[q]};
      s.h = {im.h[p], im.h[q]};
      s.v.assign(static_cast<std::size_t>(s.n[0]) * s.n[1], 0);
      for (int l = 0; l < im.n[d]; ++l) {
        for (int x = 0; x < s.n[0]; ++x)
          for (int y = 0; y < s.n[1]; ++y) {
            std::array<int, 3> i;
            i[d] = l;
            i[p] = x;
            i[q] = y;
            s.v[static_cast<std::size_t>(x) * s.n[1] + y] = (closing > 0 ? cl : im).v[im.idx(i)];
          }
        w += static_cast<double>(voxel_euler(s)) * im.h[d];
      }
    }
    o.mean_curvature = 2 * pi * w / 3.0;
  }
  return o;
}

}  // namespace mref
