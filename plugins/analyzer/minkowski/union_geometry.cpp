// Exact Minkowski functionals of unions of balls / discs: see union_geometry.hpp and
// docs/minkowski.md for the method and the formulas.
#include "union_geometry.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Regular_triangulation_3.h>
#include <CGAL/Regular_triangulation_face_base_2.h>
#include <CGAL/Regular_triangulation_vertex_base_2.h>
#include <CGAL/Regular_triangulation_cell_base_3.h>
#include <CGAL/Regular_triangulation_vertex_base_3.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

namespace modmd::minkowski {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

constexpr double kPi = 3.14159265358979323846;
// A simplex belongs to the alpha complex at radius R when its alpha value is <= R^2 (closed
// balls: touching balls are connected); the relative slack absorbs rounding in the alpha values.
constexpr double kAlphaSlack = 1e-12;

double clamp1(double v) { return std::max(-1.0, std::min(1.0, v)); }

using V3 = std::array<double, 3>;
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Points with their periodic images near the box and far dummies that bound every cell.
// kind: >= 0 original (index into the deduplicated input order is irrelevant), -1 image,
// -2 dummy.
template <int D>
struct Replicated {
  std::vector<std::array<double, D>> p;
  std::vector<int> kind;
  std::vector<int> src;  // index of the original (-1 for dummies)
};

template <int D>
Replicated<D> replicate(const std::vector<std::array<double, D>>& x, const std::array<double, D>& L,
                        const std::array<bool, D>& periodic, double rmax) {
  for (int k = 0; k < D; ++k)
    if (periodic[k] && !(L[k] > 0 && std::isfinite(L[k])))
      throw std::invalid_argument("minkowski: periodic axis with a non-positive box length");
  Replicated<D> r;
  const double margin = 2.0 * rmax * (1.0 + 1e-9) + 1e-12;
  std::array<int, D> nimg{};
  for (int k = 0; k < D; ++k) nimg[k] = periodic[k] ? static_cast<int>(std::ceil(margin / L[k])) + 1 : 0;
  std::array<double, D> lo, hi;
  for (int k = 0; k < D; ++k) {
    lo[k] = std::numeric_limits<double>::max();
    hi[k] = -lo[k];
  }
  std::vector<std::array<double, D>> w(x.size());
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int k = 0; k < D; ++k) {
      double v = x[i][k];
      if (!std::isfinite(v)) throw std::invalid_argument("minkowski: non-finite position");
      if (periodic[k]) {
        v -= L[k] * std::floor(v / L[k]);
        if (v >= L[k] || v < 0) v = 0;
      }
      w[i][k] = v;
    }
  // all shifts n with |n_k| <= nimg[k]
  std::array<int, D> n;
  for (int k = 0; k < D; ++k) n[k] = -nimg[k];
  for (;;) {
    bool zero = true;
    for (int k = 0; k < D; ++k) zero = zero && n[k] == 0;
    for (std::size_t i = 0; i < w.size(); ++i) {
      std::array<double, D> q;
      bool keep = true;
      for (int k = 0; k < D; ++k) {
        q[k] = w[i][k] + n[k] * (periodic[k] ? L[k] : 0.0);
        if (periodic[k] && (q[k] < -margin || q[k] > L[k] + margin)) keep = false;
      }
      if (!keep) continue;
      r.p.push_back(q);
      r.kind.push_back(zero ? static_cast<int>(i) : -1);
      r.src.push_back(static_cast<int>(i));
      for (int k = 0; k < D; ++k) {
        lo[k] = std::min(lo[k], q[k]);
        hi[k] = std::max(hi[k], q[k]);
      }
    }
    int k = 0;
    while (k < D && ++n[k] > nimg[k]) {
      n[k] = -nimg[k];
      ++k;
    }
    if (k == D) break;
  }
  // dummies: corners and face centres of a cube around everything, farther than 2 R_max from
  // every point, so they change no cell within R_max of a point and no alpha simplex <= R_max
  std::array<double, D> c;
  double half = 0;
  for (int k = 0; k < D; ++k) {
    if (x.empty()) lo[k] = hi[k] = 0;
    c[k] = 0.5 * (lo[k] + hi[k]);
    half = std::max(half, 0.5 * (hi[k] - lo[k]));
  }
  const double s = 2.0 * (half * std::sqrt(static_cast<double>(D))) + 2.0 * margin + 1.0 + half;
  std::array<int, D> m;
  for (int k = 0; k < D; ++k) m[k] = -1;
  for (;;) {
    bool all_zero = true;
    for (int k = 0; k < D; ++k) all_zero = all_zero && m[k] == 0;
    int nz = 0;
    for (int k = 0; k < D; ++k) nz += m[k] != 0;
    if (!all_zero && (nz == D || nz == 1)) {
      std::array<double, D> q;
      for (int k = 0; k < D; ++k) q[k] = c[k] + s * m[k];
      r.p.push_back(q);
      r.kind.push_back(-2);
      r.src.push_back(-1);
    }
    int k = 0;
    while (k < D && ++m[k] > 1) {
      m[k] = -1;
      ++k;
    }
    if (k == D) break;
  }
  return r;
}

double check_radii(const std::vector<double>& radii) {
  double rmax = 0;
  for (double R : radii) {
    if (!(R >= 0) || !std::isfinite(R)) throw std::invalid_argument("minkowski: radii must be finite and >= 0");
    rmax = std::max(rmax, R);
  }
  return rmax;
}

// Alpha values of the simplices with their weights (#original vertices / #vertices, in units
// of 1/12 so that the sums are exact integers), for chi.
struct AlphaList {
  std::vector<std::pair<double, long>> e, t, T;  // (alpha, 12 * weight)
  long vertices = 0;                              // 12 * count
  // chi at radius R (sorted lists with prefix weights)
  std::vector<double> ea, ta, Ta;
  std::vector<long> ew, tw, Tw;
  void finalize() {
    auto prep = [](std::vector<std::pair<double, long>>& v, std::vector<double>& a, std::vector<long>& w) {
      std::sort(v.begin(), v.end());
      a.resize(v.size());
      w.resize(v.size() + 1);
      w[0] = 0;
      for (std::size_t i = 0; i < v.size(); ++i) {
        a[i] = v[i].first;
        w[i + 1] = w[i] + v[i].second;
      }
    };
    prep(e, ea, ew);
    prep(t, ta, tw);
    prep(T, Ta, Tw);
  }
  double chi(double R) const {
    const double r2 = R * R * (1 + kAlphaSlack);
    auto count = [r2](const std::vector<double>& a, const std::vector<long>& w) {
      return w[static_cast<std::size_t>(std::upper_bound(a.begin(), a.end(), r2) - a.begin())];
    };
    const long c = vertices - count(ea, ew) + count(ta, tw) - (Ta.empty() ? 0 : count(Ta, Tw));
    return static_cast<double>(c) / 12.0;
  }
};

// ---- 3D flag: orthoscheme (p, F, E, V) with legs a = |pF|, b = |FE|, c = |EV| -------------
struct Flag3 {
  double s;            // sign of the flag in the signed decomposition of the cell
  double a, b, c;      // leg lengths (>= 0)
  double rt, rT;       // sqrt(a^2 + b^2), sqrt(a^2 + b^2 + c^2)
  double omega;        // solid angle of the triangle FEV seen from p
  double thv;          // angle of FV against FE
  double vol_full;     // abc / 6
};

Flag3 make_flag3(double s, double a, double b, double c) {
  Flag3 f;
  f.s = s;
  f.a = a;
  f.b = b;
  f.c = c;
  f.rt = std::sqrt(a * a + b * b);
  f.rT = std::sqrt(a * a + b * b + c * c);
  f.thv = std::atan2(c, b);
  const double bc = std::sqrt(b * b + c * c);
  const double sv = bc > 0 ? c / bc : 0.0;
  f.omega = f.thv - std::asin(clamp1(a * sv / f.rt));
  f.vol_full = a * b * c / 6.0;
  return f;
}

}  // namespace

std::vector<Functionals3> union_of_balls(const std::vector<std::array<double, 3>>& x,
                                         const std::array<double, 3>& L,
                                         const std::array<bool, 3>& periodic,
                                         const std::vector<double>& radii) {
  const double rmax = check_radii(radii);
  std::vector<Functionals3> out(radii.size());
  if (x.empty()) return out;
  const Replicated<3> rep = replicate<3>(x, L, periodic, rmax);

  struct VInfo {
    int kind = -2;           // >= 0 original, -1 image, -2 dummy
    std::uint32_t id = 0;    // index into vp
  };
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<VInfo, K>;
  using Cb = CGAL::Triangulation_cell_base_with_info_3<std::uint32_t, K, CGAL::Delaunay_triangulation_cell_base_3<K>>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
  using DT = CGAL::Delaunay_triangulation_3<K, Tds>;
  std::vector<std::pair<K::Point_3, VInfo>> pts;
  pts.reserve(rep.p.size());
  for (std::size_t i = 0; i < rep.p.size(); ++i)
    pts.emplace_back(K::Point_3(rep.p[i][0], rep.p[i][1], rep.p[i][2]), VInfo{rep.kind[i], 0});
  const bool prof = std::getenv("MODMD_MINKOWSKI_PROFILE") != nullptr;
  std::clock_t t0 = std::clock();
  DT dt(pts.begin(), pts.end());
  if (prof) std::fprintf(stderr, "minkowski: %zu points, triangulation %.3f s\n", pts.size(), double(std::clock() - t0) / CLOCKS_PER_SEC);
  t0 = std::clock();

  // number the vertices and the cells
  std::vector<V3> vp;
  std::vector<int> vkind;
  vp.reserve(dt.number_of_vertices());
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) {
    v->info().id = static_cast<std::uint32_t>(vp.size());
    vp.push_back({v->point().x(), v->point().y(), v->point().z()});
    vkind.push_back(v->info().kind);
  }
  auto orig = [&](std::uint32_t i) { return vkind[i] >= 0; };
  constexpr std::uint32_t kNone = 0xffffffffu;
  std::vector<V3> cell_cc;        // circumcentres of the cells touching an original vertex
  std::vector<double> cell_alpha;
  for (auto ch = dt.all_cells_begin(); ch != dt.all_cells_end(); ++ch) ch->info() = kNone;

  AlphaList al;
  for (std::size_t i = 0; i < vp.size(); ++i) al.vertices += orig(static_cast<std::uint32_t>(i)) ? 12 : 0;

  // cells: circumcentres and alpha values; flags (i, ij, ijk, ijkl) for original i
  std::vector<Flag3> flags;
  flags.reserve(static_cast<std::size_t>(al.vertices / 12) * 170);  // ~163 per point for Poisson
  for (auto ch = dt.finite_cells_begin(); ch != dt.finite_cells_end(); ++ch) {
    std::array<std::uint32_t, 4> v;
    int norig = 0;
    for (int k = 0; k < 4; ++k) {
      v[k] = ch->vertex(k)->info().id;
      norig += orig(v[k]);
    }
    if (norig == 0) continue;
    const V3& p0 = vp[v[0]];
    const V3 u = sub(vp[v[1]], p0), w = sub(vp[v[2]], p0), z = sub(vp[v[3]], p0);
    const double det = dot(u, cross(w, z));
    const V3 wz = cross(w, z), zu = cross(z, u), uw = cross(u, w);
    const double uu = dot(u, u), ww = dot(w, w), zz = dot(z, z);
    V3 cc;  // circumcentre - p0
    for (int k = 0; k < 3; ++k) cc[k] = (uu * wz[k] + ww * zu[k] + zz * uw[k]) / (2.0 * det);
    const V3 ccabs = {p0[0] + cc[0], p0[1] + cc[1], p0[2] + cc[2]};
    ch->info() = static_cast<std::uint32_t>(cell_cc.size());
    cell_cc.push_back(ccabs);
    cell_alpha.push_back(dot(cc, cc));
    al.T.emplace_back(dot(cc, cc), 3L * norig);
    for (int ii = 0; ii < 4; ++ii) {
      if (!orig(v[ii])) continue;
      const V3& pi = vp[v[ii]];
      for (int jj = 0; jj < 4; ++jj) {
        if (jj == ii) continue;
        for (int kk = 0; kk < 4; ++kk) {
          if (kk == ii || kk == jj) continue;
          const int ll = 6 - ii - jj - kk;
          const V3 e = sub(vp[v[jj]], pi), g = sub(vp[v[kk]], pi), h = sub(vp[v[ll]], pi);
          const double a = 0.5 * std::sqrt(dot(e, e));
          // b = a cot(angle at k): signed distance from the edge midpoint to the triangle's
          // circumcentre, positive towards k
          const V3 ki = sub(pi, vp[v[kk]]), kj = sub(vp[v[jj]], vp[v[kk]]);
          const V3 kx = cross(ki, kj);
          const double nk = std::sqrt(dot(kx, kx));
          const double b = a * dot(ki, kj) / nk;
          // c: signed distance from the triangle's circumcentre to the cell's, towards l
          V3 n = cross(e, g);
          const double nn = std::sqrt(dot(n, n));
          const double side = dot(n, h) > 0 ? 1.0 : -1.0;
          const V3 d = sub(ccabs, pi);
          const double c = side * dot(d, n) / nn;
          const double sg = (b < 0 ? -1.0 : 1.0) * (c < 0 ? -1.0 : 1.0);
          flags.push_back(make_flag3(sg, a, std::fabs(b), std::fabs(c)));
        }
      }
    }
  }

  // triangles: alpha = r_t^2 if both neighbouring circumcentres lie on the side of their cell's
  // fourth vertex (the triangle's circumcentre is on its Voronoi edge), else the smaller cell
  // alpha. Stored per (cell, facet index) for the edges below.
  std::vector<double> facet_alpha(4 * cell_cc.size(), std::numeric_limits<double>::infinity());
  for (auto fit = dt.finite_facets_begin(); fit != dt.finite_facets_end(); ++fit) {
    const DT::Cell_handle c1 = fit->first;
    const int i1 = fit->second;
    std::array<std::uint32_t, 3> v;
    int norig = 0, m = 0;
    for (int k = 0; k < 4; ++k)
      if (k != i1) {
        v[m] = c1->vertex(k)->info().id;
        norig += orig(v[m]);
        ++m;
      }
    if (norig == 0) continue;
    const DT::Cell_handle c2 = c1->neighbor(i1);
    const int i2 = c2->index(c1);
    const V3& p0 = vp[v[0]];
    const V3 u = sub(vp[v[1]], p0), w = sub(vp[v[2]], p0);
    const V3 uw = cross(u, w);
    const double uw2 = dot(uw, uw);
    const double uu = dot(u, u), ww = dot(w, w);
    // circumcentre - p0 = (|u|^2 w - |w|^2 u) x (u x w) / (2 |u x w|^2)
    const V3 t1 = cross(V3{uu * w[0] - ww * u[0], uu * w[1] - ww * u[1], uu * w[2] - ww * u[2]}, uw);
    V3 cc;
    for (int k = 0; k < 3; ++k) cc[k] = t1[k] / (2.0 * uw2);
    const double rt2 = dot(cc, cc);
    double amin = std::numeric_limits<double>::infinity();
    bool gabriel = true;
    for (const auto& [ch, opp] : {std::pair{c1, i1}, std::pair{c2, i2}}) {
      if (dt.is_infinite(ch) || ch->info() == kNone) {
        gabriel = false;
        continue;
      }
      const V3 q = sub(vp[ch->vertex(opp)->info().id], p0);
      const double side = dot(uw, q) > 0 ? 1.0 : -1.0;
      const V3 ccell = sub(cell_cc[ch->info()], p0);
      if (side * dot(uw, sub(ccell, cc)) < 0) gabriel = false;
      amin = std::min(amin, cell_alpha[ch->info()]);
    }
    const double alpha = gabriel ? rt2 : amin;
    if (c1->info() != kNone) facet_alpha[4 * c1->info() + i1] = alpha;
    if (c2->info() != kNone) facet_alpha[4 * c2->info() + i2] = alpha;
    al.t.emplace_back(alpha, 4L * norig);
  }
  // edges: alpha = a^2 if every triangle around the edge has an acute angle opposite it, else
  // the smallest triangle alpha
  for (auto eit = dt.finite_edges_begin(); eit != dt.finite_edges_end(); ++eit) {
    const std::uint32_t i = eit->first->vertex(eit->second)->info().id,
                        j = eit->first->vertex(eit->third)->info().id;
    const int norig = orig(i) + orig(j);
    if (norig == 0) continue;
    const V3 e = sub(vp[j], vp[i]);
    const double a2 = 0.25 * dot(e, e);
    bool gabriel = true;
    double amin = std::numeric_limits<double>::infinity();
    auto fc = dt.incident_facets(*eit), done = fc;
    do {
      const DT::Cell_handle ch = fc->first;
      const int opp = fc->second;
      if (!dt.is_infinite(*fc)) {
        std::uint32_t k = 0;
        for (int m = 0; m < 4; ++m)
          if (m != opp) {
            const std::uint32_t id = ch->vertex(m)->info().id;
            if (id != i && id != j) k = id;
          }
        if (dot(sub(vp[i], vp[k]), sub(vp[j], vp[k])) < 0) gabriel = false;
        DT::Cell_handle c = ch;
        int o = opp;
        if (c->info() == kNone) {  // the facet's other cell touches the original too
          c = ch->neighbor(opp);
          o = c->index(ch);
        }
        if (c->info() != kNone) amin = std::min(amin, facet_alpha[4 * c->info() + o]);
      } else {
        gabriel = false;
      }
      ++fc;
    } while (fc != done);
    al.e.emplace_back(gabriel ? a2 : amin, 6L * norig);
  }
  al.finalize();

  if (prof) std::fprintf(stderr, "minkowski: %zu flags, flags and alpha values %.3f s\n", flags.size(), double(std::clock() - t0) / CLOCKS_PER_SEC);
  t0 = std::clock();
  // sums over the flags, radii in increasing order: a flag is "inner" (R <= a: a cone of the
  // ball, sum of its solid angle), "active" (a < R < r_T: closed forms below) or "full"
  // (R >= r_T: the whole orthoscheme, sum of its volume); each flag is active over one interval.
  std::sort(flags.begin(), flags.end(), [](const Flag3& p, const Flag3& q) { return p.a < q.a; });
  std::vector<std::size_t> order(radii.size());
  for (std::size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return radii[p] < radii[q]; });
  double om_in = 0, vol_full = 0;
  for (const Flag3& f : flags) om_in += f.s * f.omega;
  std::vector<Flag3> active;
  std::size_t next = 0;
  for (std::size_t r : order) {
    const double R = radii[r], R2 = R * R, R3 = R2 * R;
    while (next < flags.size() && flags[next].a < R) {
      om_in -= flags[next].s * flags[next].omega;
      active.push_back(flags[next++]);
    }
    double vol = 0, area = 0, arc = 0;
    for (std::size_t k = 0; k < active.size();) {
      const Flag3& f = active[k];
      if (R >= f.rT) {
        vol_full += f.s * f.vol_full;
        active[k] = active.back();
        active.pop_back();
        continue;
      }
      ++k;
      const double rho2 = R2 - f.a * f.a, rho = std::sqrt(rho2);
      double omd, ad, ang;
      if (rho <= f.b) {
        omd = f.thv * (1.0 - f.a / R);
        ad = 0.5 * rho2 * f.thv;
        ang = f.thv;
      } else {
        const double q = std::sqrt(std::max(0.0, rho2 - f.b * f.b));
        const double th0 = std::atan2(q, f.b);
        const double dth = std::max(0.0, f.thv - th0);
        omd = th0 - std::asin(clamp1(f.a * (q / rho) / f.rt)) + dth * (1.0 - f.a / R);
        ad = 0.5 * f.b * q + 0.5 * rho2 * dth;
        ang = dth;
      }
      const double oms = f.omega - omd;
      vol += f.s * (R3 * oms / 3.0 + f.a * ad / 3.0);
      area += f.s * R2 * oms;
      arc += f.s * rho * ang * std::asin(clamp1(f.a / R));
    }
    Functionals3& o = out[r];
    o.volume = vol + vol_full + R3 * om_in / 3.0;
    o.area = area + R2 * om_in;
    o.mean_curvature = R > 0 ? o.area / R - 0.5 * arc : 0.0;
    o.euler = al.chi(R);
    if (R == 0) o.volume = o.area = o.mean_curvature = 0;
  }
  if (prof) std::fprintf(stderr, "minkowski: %zu radii %.3f s\n", radii.size(), double(std::clock() - t0) / CLOCKS_PER_SEC);
  return out;
}

// ---- 3D, unequal radii: power diagram, one regular triangulation per radius ----------------
// Same decomposition with the power diagram of the balls B(x_i, s_i), s_i = radius_i + R: within
// its power cell the union is ball i; legs a (signed distance to the power plane), b, c from the
// power centres; the flag sign is sgn a sgn b sgn c (x_i may lie outside its own cell). Alpha
// values are powers (<= 0: in the complex).
namespace {
Functionals3 weighted_one(const std::vector<std::array<double, 3>>& x, const std::vector<double>& s,
                          const std::array<double, 3>& L, const std::array<bool, 3>& periodic) {
  Functionals3 out;
  double smax = 0;
  for (double v : s) smax = std::max(smax, v);
  const Replicated<3> rep = replicate<3>(x, L, periodic, smax);
  struct WInfo {
    int kind = -2;
    std::uint32_t id = 0;
  };
  using Vb = CGAL::Triangulation_vertex_base_with_info_3<WInfo, K, CGAL::Regular_triangulation_vertex_base_3<K>>;
  using Cb = CGAL::Triangulation_cell_base_with_info_3<std::uint32_t, K, CGAL::Regular_triangulation_cell_base_3<K>>;
  using Tds = CGAL::Triangulation_data_structure_3<Vb, Cb>;
  using RT = CGAL::Regular_triangulation_3<K, Tds>;
  std::vector<std::pair<RT::Weighted_point, WInfo>> pts;
  for (std::size_t i = 0; i < rep.p.size(); ++i) {
    const double r = rep.src[i] >= 0 ? s[static_cast<std::size_t>(rep.src[i])] : 0.0;
    pts.emplace_back(RT::Weighted_point(K::Point_3(rep.p[i][0], rep.p[i][1], rep.p[i][2]), r * r), WInfo{rep.kind[i], 0});
  }
  RT rt(pts.begin(), pts.end());
  std::vector<V3> vp;
  std::vector<double> vw;
  std::vector<int> vkind;
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    v->info().id = static_cast<std::uint32_t>(vp.size());
    vp.push_back({v->point().x(), v->point().y(), v->point().z()});
    vw.push_back(v->point().weight());
    vkind.push_back(v->info().kind);
  }
  auto orig = [&](std::uint32_t i) { return vkind[i] >= 0; };
  constexpr std::uint32_t kNone = 0xffffffffu;
  for (auto ch = rt.all_cells_begin(); ch != rt.all_cells_end(); ++ch) ch->info() = kNone;
  std::vector<V3> cell_cc;
  std::vector<double> cell_pow;
  long chi12 = 0;
  // power centre of a triangle relative to p (in its plane): E = alpha e + beta g
  auto tri_centre = [](const V3& e, const V3& g, double ce, double cg) {
    const double ee = dot(e, e), eg = dot(e, g), gg = dot(g, g), det = ee * gg - eg * eg;
    const double al = 0.5 * (ce * gg - cg * eg) / det, be = 0.5 * (cg * ee - ce * eg) / det;
    return V3{al * e[0] + be * g[0], al * e[1] + be * g[1], al * e[2] + be * g[2]};
  };
  for (auto ch = rt.finite_cells_begin(); ch != rt.finite_cells_end(); ++ch) {
    std::array<std::uint32_t, 4> v;
    int norig = 0;
    for (int k = 0; k < 4; ++k) {
      v[k] = ch->vertex(k)->info().id;
      norig += orig(v[k]);
    }
    if (norig == 0) continue;
    const V3& p0 = vp[v[0]];
    const V3 u = sub(vp[v[1]], p0), w = sub(vp[v[2]], p0), z = sub(vp[v[3]], p0);
    const double det = dot(u, cross(w, z));
    const V3 wz = cross(w, z), zu = cross(z, u), uw = cross(u, w);
    const double au = dot(u, u) + vw[v[0]] - vw[v[1]], aw = dot(w, w) + vw[v[0]] - vw[v[2]],
                 az = dot(z, z) + vw[v[0]] - vw[v[3]];
    V3 cc;
    for (int k = 0; k < 3; ++k) cc[k] = (au * wz[k] + aw * zu[k] + az * uw[k]) / (2.0 * det);
    const V3 ccabs = {p0[0] + cc[0], p0[1] + cc[1], p0[2] + cc[2]};
    ch->info() = static_cast<std::uint32_t>(cell_cc.size());
    cell_cc.push_back(ccabs);
    const double pw = dot(cc, cc) - vw[v[0]];
    cell_pow.push_back(pw);
    if (pw <= 1e-12 * vw[v[0]]) chi12 -= 3L * norig;
    for (int ii = 0; ii < 4; ++ii) {
      if (!orig(v[ii])) continue;
      const V3& pi = vp[v[ii]];
      const double wi = vw[v[ii]], R = std::sqrt(wi);
      for (int jj = 0; jj < 4; ++jj) {
        if (jj == ii) continue;
        for (int kk = 0; kk < 4; ++kk) {
          if (kk == ii || kk == jj) continue;
          const int ll = 6 - ii - jj - kk;
          const V3 e = sub(vp[v[jj]], pi), g = sub(vp[v[kk]], pi), h = sub(vp[v[ll]], pi);
          const double en = std::sqrt(dot(e, e));
          const double a = (dot(e, e) + wi - vw[v[jj]]) / (2.0 * en);
          const V3 F = {e[0] * a / en, e[1] * a / en, e[2] * a / en};
          const V3 E = tri_centre(e, g, dot(e, e) + wi - vw[v[jj]], dot(g, g) + wi - vw[v[kk]]);
          const double gn = dot(g, e) / en;
          V3 m = {g[0] - gn * e[0] / en, g[1] - gn * e[1] / en, g[2] - gn * e[2] / en};
          const double mn = std::sqrt(dot(m, m));
          const double b = dot(sub(E, F), m) / mn;
          const V3 n = cross(e, g);
          const double nn = std::sqrt(dot(n, n));
          const double side = dot(n, h) > 0 ? 1.0 : -1.0;
          const double c = side * dot(sub(sub(ccabs, pi), E), n) / nn;
          const double sg = (a < 0 ? -1.0 : 1.0) * (b < 0 ? -1.0 : 1.0) * (c < 0 ? -1.0 : 1.0);
          const Flag3 f = make_flag3(sg, std::fabs(a), std::fabs(b), std::fabs(c));
          if (R <= f.a) {
            out.volume += f.s * R * R * R * f.omega / 3.0;
            out.area += f.s * R * R * f.omega;
            out.mean_curvature += f.s * R * f.omega;
          } else if (R >= f.rT) {
            out.volume += f.s * f.vol_full;
          } else {
            const double rho2 = R * R - f.a * f.a, rho = std::sqrt(rho2);
            double omd, ad, ang;
            if (rho <= f.b) {
              omd = f.thv * (1.0 - f.a / R);
              ad = 0.5 * rho2 * f.thv;
              ang = f.thv;
            } else {
              const double q = std::sqrt(std::max(0.0, rho2 - f.b * f.b));
              const double th0 = std::atan2(q, f.b);
              const double dth = std::max(0.0, f.thv - th0);
              omd = th0 - std::asin(clamp1(f.a * (q / rho) / f.rt)) + dth * (1.0 - f.a / R);
              ad = 0.5 * f.b * q + 0.5 * rho2 * dth;
              ang = dth;
            }
            const double oms = f.omega - omd;
            out.volume += f.s * (R * R * R * oms / 3.0 + f.a * ad / 3.0);
            out.area += f.s * R * R * oms;
            const double sj = std::sqrt(vw[v[jj]]);
            const double th = std::acos(clamp1((wi + vw[v[jj]] - dot(e, e)) / (2.0 * R * sj)));
            // the arc lies in the facet plane: its sign is sgn b sgn c (without sgn a)
            out.mean_curvature += f.s * R * oms - (a < 0 ? -1.0 : 1.0) * f.s * 0.25 * rho * ang * th;
          }
        }
      }
    }
  }
  // triangles
  std::unordered_map<std::uint64_t, double> tri_val;
  auto key3 = [](std::uint64_t a, std::uint64_t b, std::uint64_t c) {
    if (a > b) std::swap(a, b);
    if (b > c) std::swap(b, c);
    if (a > b) std::swap(a, b);
    return (a << 42) | (b << 21) | c;
  };
  for (auto fit = rt.finite_facets_begin(); fit != rt.finite_facets_end(); ++fit) {
    const RT::Cell_handle c1 = fit->first;
    const int i1 = fit->second;
    std::array<std::uint32_t, 3> v;
    int norig = 0, mm = 0;
    for (int k = 0; k < 4; ++k)
      if (k != i1) {
        v[mm] = c1->vertex(k)->info().id;
        norig += orig(v[mm]);
        ++mm;
      }
    if (norig == 0) continue;
    const RT::Cell_handle c2 = c1->neighbor(i1);
    const int i2 = c2->index(c1);
    const V3& p0 = vp[v[0]];
    const V3 e = sub(vp[v[1]], p0), g = sub(vp[v[2]], p0);
    const V3 E = tri_centre(e, g, dot(e, e) + vw[v[0]] - vw[v[1]], dot(g, g) + vw[v[0]] - vw[v[2]]);
    const V3 n = cross(e, g);
    double vmin = std::numeric_limits<double>::infinity();
    bool gabriel = true;
    for (const auto& [ch, opp] : {std::pair{c1, i1}, std::pair{c2, i2}}) {
      if (rt.is_infinite(ch) || ch->info() == kNone) {
        gabriel = false;
        continue;
      }
      const V3 q = sub(vp[ch->vertex(opp)->info().id], p0);
      const double side = dot(n, q) > 0 ? 1.0 : -1.0;
      if (side * dot(n, sub(sub(cell_cc[ch->info()], p0), E)) < 0) gabriel = false;
      vmin = std::min(vmin, cell_pow[ch->info()]);
    }
    const double val = gabriel ? dot(E, E) - vw[v[0]] : vmin;
    tri_val.emplace(key3(v[0], v[1], v[2]), val);
    if (val <= 1e-12 * vw[v[0]]) chi12 += 4L * norig;
  }
  // edges and vertices
  std::vector<double> vert_val(vp.size(), std::numeric_limits<double>::infinity());
  std::vector<char> inside(vp.size(), 1);
  for (auto eit = rt.finite_edges_begin(); eit != rt.finite_edges_end(); ++eit) {
    const std::uint32_t i = eit->first->vertex(eit->second)->info().id, j = eit->first->vertex(eit->third)->info().id;
    const int norig = orig(i) + orig(j);
    if (norig == 0) continue;
    const V3 e = sub(vp[j], vp[i]);
    const double ee = dot(e, e), en = std::sqrt(ee);
    const double a = (ee + vw[i] - vw[j]) / (2.0 * en), aj = en - a;
    if (a < 0) inside[i] = 0;
    if (aj < 0) inside[j] = 0;
    // the minimum power over the dual facet: at the facet's power centre F if F lies in the
    // facet (every b > 0), else on its boundary (the smallest triangle value)
    bool in_facet = true;
    double vmin = std::numeric_limits<double>::infinity();
    auto fc = rt.incident_facets(*eit), done = fc;
    do {
      if (rt.is_infinite(*fc)) {
        in_facet = false;
      } else {
        const RT::Cell_handle ch = fc->first;
        const int opp = fc->second;
        std::uint32_t k = 0;
        for (int m2 = 0; m2 < 4; ++m2)
          if (m2 != opp) {
            const std::uint32_t id = ch->vertex(m2)->info().id;
            if (id != i && id != j) k = id;
          }
        const V3 g = sub(vp[k], vp[i]);
        const V3 E = tri_centre(e, g, ee + vw[i] - vw[j], dot(g, g) + vw[i] - vw[k]);
        const V3 F = {e[0] * a / en, e[1] * a / en, e[2] * a / en};
        const double gn = dot(g, e) / en;
        const V3 m = {g[0] - gn * e[0] / en, g[1] - gn * e[1] / en, g[2] - gn * e[2] / en};
        if (dot(sub(E, F), m) < 0) in_facet = false;
        const auto it = tri_val.find(key3(i, j, k));
        if (it != tri_val.end()) vmin = std::min(vmin, it->second);
      }
      ++fc;
    } while (fc != done);
    const double val_edge = in_facet ? a * a - vw[i] : vmin;
    if (val_edge <= 1e-12 * vw[i]) chi12 -= 6L * norig;
    vert_val[i] = std::min(vert_val[i], val_edge);
    vert_val[j] = std::min(vert_val[j], val_edge);
  }
  for (std::size_t i = 0; i < vp.size(); ++i) {
    if (!orig(static_cast<std::uint32_t>(i))) continue;
    const double val = inside[i] ? -vw[i] : vert_val[i];
    if (val <= 1e-12 * vw[i]) chi12 += 12;
  }
  out.euler = static_cast<double>(chi12) / 12.0;
  return out;
}
}  // namespace

std::vector<Functionals3> union_of_balls_radii(const std::vector<std::array<double, 3>>& x,
                                               const std::vector<double>& radius, const std::array<double, 3>& L,
                                               const std::array<bool, 3>& periodic, const std::vector<double>& radii) {
  check_radii(radii);
  if (radius.size() != x.size()) throw std::invalid_argument("minkowski: one radius per centre");
  std::vector<Functionals3> out(radii.size());
  if (x.empty()) return out;
  for (std::size_t r = 0; r < radii.size(); ++r) {
    std::vector<double> s(radius.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      if (!(radius[i] >= 0)) throw std::invalid_argument("minkowski: particle radii must be >= 0");
      s[i] = radius[i] + radii[r];
    }
    out[r] = weighted_one(x, s, L, periodic);
  }
  return out;
}

// ---- 2D ---------------------------------------------------------------------------------
std::vector<Functionals2> union_of_discs(const std::vector<std::array<double, 2>>& x,
                                         const std::array<double, 2>& L,
                                         const std::array<bool, 2>& periodic,
                                         const std::vector<double>& radii) {
  const double rmax = check_radii(radii);
  std::vector<Functionals2> out(radii.size());
  if (x.empty()) return out;
  const Replicated<2> rep = replicate<2>(x, L, periodic, rmax);
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb, CGAL::Triangulation_face_base_2<K>>;
  using DT = CGAL::Delaunay_triangulation_2<K, Tds>;
  std::vector<std::pair<K::Point_2, int>> pts;
  for (std::size_t i = 0; i < rep.p.size(); ++i) pts.emplace_back(K::Point_2(rep.p[i][0], rep.p[i][1]), rep.kind[i]);
  DT dt(pts.begin(), pts.end());

  struct Flag2 {
    double s, a, b, rt, thv, area_full;
  };
  std::vector<Flag2> flags;
  AlphaList al;
  for (auto v = dt.finite_vertices_begin(); v != dt.finite_vertices_end(); ++v) al.vertices += v->info() >= 0 ? 12 : 0;
  std::unordered_map<DT::Face_handle, double> face_alpha;
  for (auto fh = dt.finite_faces_begin(); fh != dt.finite_faces_end(); ++fh) {
    int norig = 0;
    std::array<std::array<double, 2>, 3> p;
    for (int k = 0; k < 3; ++k) {
      norig += fh->vertex(k)->info() >= 0;
      p[k] = {fh->vertex(k)->point().x(), fh->vertex(k)->point().y()};
    }
    if (norig == 0) continue;
    // circumradius^2 from the vertex 0 frame
    const double ux = p[1][0] - p[0][0], uy = p[1][1] - p[0][1], wx = p[2][0] - p[0][0], wy = p[2][1] - p[0][1];
    const double det = 2.0 * (ux * wy - uy * wx);
    const double uu = ux * ux + uy * uy, ww = wx * wx + wy * wy;
    const double cx = (wy * uu - uy * ww) / det, cy = (ux * ww - wx * uu) / det;
    const double rt2 = cx * cx + cy * cy;
    face_alpha.emplace(fh, rt2);
    al.t.emplace_back(rt2, 4L * norig);
    for (int ii = 0; ii < 3; ++ii) {
      if (fh->vertex(ii)->info() < 0) continue;
      for (int jj = 0; jj < 3; ++jj) {
        if (jj == ii) continue;
        const int kk = 3 - ii - jj;
        const double ex = p[jj][0] - p[ii][0], ey = p[jj][1] - p[ii][1];
        const double a = 0.5 * std::sqrt(ex * ex + ey * ey);
        const double kix = p[ii][0] - p[kk][0], kiy = p[ii][1] - p[kk][1], kjx = p[jj][0] - p[kk][0],
                     kjy = p[jj][1] - p[kk][1];
        const double b = a * (kix * kjx + kiy * kjy) / std::fabs(kix * kjy - kiy * kjx);
        Flag2 f;
        f.s = b < 0 ? -1.0 : 1.0;
        f.a = a;
        f.b = std::fabs(b);
        f.rt = std::sqrt(a * a + b * b);
        f.thv = std::atan2(f.b, a);
        f.area_full = 0.5 * a * f.b;
        flags.push_back(f);
      }
    }
  }
  for (auto eit = dt.finite_edges_begin(); eit != dt.finite_edges_end(); ++eit) {
    const DT::Face_handle f1 = eit->first;
    const int i1 = eit->second;
    const auto vi = f1->vertex(DT::cw(i1)), vj = f1->vertex(DT::ccw(i1));
    const int norig = (vi->info() >= 0) + (vj->info() >= 0);
    if (norig == 0) continue;
    const double ex = vj->point().x() - vi->point().x(), ey = vj->point().y() - vi->point().y();
    const double a2 = 0.25 * (ex * ex + ey * ey);
    bool gabriel = true;
    double amin = std::numeric_limits<double>::infinity();
    const DT::Face_handle f2 = f1->neighbor(i1);
    for (const auto& [fh, opp] : {std::pair{f1, i1}, std::pair{f2, f2->index(f1)}}) {
      if (dt.is_infinite(fh)) {
        gabriel = false;
        continue;
      }
      const auto vk = fh->vertex(opp);
      const double kix = vi->point().x() - vk->point().x(), kiy = vi->point().y() - vk->point().y();
      const double kjx = vj->point().x() - vk->point().x(), kjy = vj->point().y() - vk->point().y();
      if (kix * kjx + kiy * kjy < 0) gabriel = false;
      amin = std::min(amin, face_alpha.at(fh));
    }
    al.e.emplace_back(gabriel ? a2 : amin, 6L * norig);
  }
  al.finalize();
  std::sort(flags.begin(), flags.end(), [](const Flag2& p, const Flag2& q) { return p.a < q.a; });
  std::vector<std::size_t> order(radii.size());
  for (std::size_t r = 0; r < order.size(); ++r) order[r] = r;
  std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return radii[p] < radii[q]; });
  double th_in = 0, area_full = 0;
  for (const Flag2& f : flags) th_in += f.s * f.thv;
  std::vector<Flag2> active;
  std::size_t next = 0;
  for (std::size_t r : order) {
    const double R = radii[r], R2 = R * R;
    while (next < flags.size() && flags[next].a < R) {
      th_in -= flags[next].s * flags[next].thv;
      active.push_back(flags[next++]);
    }
    double area = 0, per = 0;
    for (std::size_t k = 0; k < active.size();) {
      const Flag2& f = active[k];
      if (R >= f.rt) {
        area_full += f.s * f.area_full;
        active[k] = active.back();
        active.pop_back();
        continue;
      }
      ++k;
      const double q = std::sqrt(std::max(0.0, R2 - f.a * f.a));
      const double th0 = std::atan2(q, f.a);
      const double dth = std::max(0.0, f.thv - th0);
      area += f.s * (0.5 * f.a * q + 0.5 * R2 * dth);
      per += f.s * R * dth;
    }
    Functionals2& o = out[r];
    o.area = area + area_full + 0.5 * R2 * th_in;
    o.perimeter = per + R * th_in;
    o.euler = al.chi(R);
    if (R == 0) o.area = o.perimeter = 0;
  }
  return out;
}

// ---- 2D, unequal radii: power diagram, one regular triangulation per radius ----------------
// The 2D analogue of weighted_one: flags (i, edge ij, triangle ijk) are the right triangles
// (x_i, F, V) with F the foot of x_i on the power line of ij, a = (d^2 + s_i^2 - s_j^2) / 2d its
// signed distance (negative when x_i lies outside its own cell) and V the power centre of ijk,
// b the signed distance from F to V towards k; the flag sign is sgn a sgn b. Alpha values are
// powers at the same minimising points (<= 0: in the complex).
namespace {
Functionals2 weighted_one2(const std::vector<std::array<double, 2>>& x, const std::vector<double>& s,
                           const std::array<double, 2>& L, const std::array<bool, 2>& periodic) {
  Functionals2 out;
  double smax = 0;
  for (double v : s) smax = std::max(smax, v);
  const Replicated<2> rep = replicate<2>(x, L, periodic, smax);
  struct WInfo {
    int kind = -2;
    std::uint32_t id = 0;
  };
  using Vb = CGAL::Triangulation_vertex_base_with_info_2<WInfo, K, CGAL::Regular_triangulation_vertex_base_2<K>>;
  using Fb = CGAL::Regular_triangulation_face_base_2<K>;
  using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
  using RT = CGAL::Regular_triangulation_2<K, Tds>;
  std::vector<std::pair<RT::Weighted_point, WInfo>> pts;
  pts.reserve(rep.p.size());
  for (std::size_t i = 0; i < rep.p.size(); ++i) {
    const double r = rep.src[i] >= 0 ? s[static_cast<std::size_t>(rep.src[i])] : 0.0;
    pts.emplace_back(RT::Weighted_point(K::Point_2(rep.p[i][0], rep.p[i][1]), r * r), WInfo{rep.kind[i], 0});
  }
  RT rt(pts.begin(), pts.end());
  using P2 = std::array<double, 2>;
  std::vector<P2> vp;
  std::vector<double> vw;
  std::vector<int> vkind;
  for (auto v = rt.finite_vertices_begin(); v != rt.finite_vertices_end(); ++v) {
    v->info().id = static_cast<std::uint32_t>(vp.size());
    vp.push_back({v->point().x(), v->point().y()});
    vw.push_back(v->point().weight());
    vkind.push_back(v->info().kind);
  }
  auto orig = [&](std::uint32_t i) { return vkind[i] >= 0; };
  // power centre of the triangle (p0, p1, p2), absolute
  auto centre = [&](std::uint32_t i0, std::uint32_t i1, std::uint32_t i2) {
    const double ux = vp[i1][0] - vp[i0][0], uy = vp[i1][1] - vp[i0][1];
    const double wx = vp[i2][0] - vp[i0][0], wy = vp[i2][1] - vp[i0][1];
    const double cu = ux * ux + uy * uy + vw[i0] - vw[i1], cw = wx * wx + wy * wy + vw[i0] - vw[i2];
    const double det = 2.0 * (ux * wy - uy * wx);
    return P2{vp[i0][0] + (cu * wy - cw * uy) / det, vp[i0][1] + (ux * cw - wx * cu) / det};
  };
  // signed distance from the foot F of i on the power line of ij to the point V, towards k
  struct Leg {
    double a, b;
  };
  auto legs = [&](std::uint32_t i, std::uint32_t j, std::uint32_t k, const P2& V) {
    const double ex = vp[j][0] - vp[i][0], ey = vp[j][1] - vp[i][1], ee = ex * ex + ey * ey, en = std::sqrt(ee);
    const double a = (ee + vw[i] - vw[j]) / (2.0 * en);
    const double gx = vp[k][0] - vp[i][0], gy = vp[k][1] - vp[i][1];
    const double gn = (gx * ex + gy * ey) / ee;
    const double mx = gx - gn * ex, my = gy - gn * ey, mn = std::hypot(mx, my);
    const double b = ((V[0] - vp[i][0]) * mx + (V[1] - vp[i][1]) * my) / mn;  // F - x_i is along e
    return Leg{a, b};
  };
  std::unordered_map<RT::Face_handle, double> face_val;
  long chi12 = 0;
  for (auto fh = rt.finite_faces_begin(); fh != rt.finite_faces_end(); ++fh) {
    std::array<std::uint32_t, 3> v;
    int norig = 0;
    for (int k = 0; k < 3; ++k) {
      v[k] = fh->vertex(k)->info().id;
      norig += orig(v[k]);
    }
    if (norig == 0) continue;
    const P2 V = centre(v[0], v[1], v[2]);
    const double pw = (V[0] - vp[v[0]][0]) * (V[0] - vp[v[0]][0]) + (V[1] - vp[v[0]][1]) * (V[1] - vp[v[0]][1]) - vw[v[0]];
    face_val.emplace(fh, pw);
    if (pw <= 1e-12 * vw[v[0]]) chi12 += 4L * norig;
    for (int ii = 0; ii < 3; ++ii) {
      if (!orig(v[ii])) continue;
      const double R = std::sqrt(vw[v[ii]]), R2 = vw[v[ii]];
      for (int jj = 0; jj < 3; ++jj) {
        if (jj == ii) continue;
        const int kk = 3 - ii - jj;
        const Leg lg = legs(v[ii], v[jj], v[kk], V);
        const double sg = (lg.a < 0 ? -1.0 : 1.0) * (lg.b < 0 ? -1.0 : 1.0);
        const double a = std::fabs(lg.a), b = std::fabs(lg.b), rt2 = a * a + b * b;
        const double thv = std::atan2(b, a);
        if (R <= a) {
          out.area += sg * 0.5 * R2 * thv;
          out.perimeter += sg * R * thv;
        } else if (R2 >= rt2) {
          out.area += sg * 0.5 * a * b;
        } else {
          const double q = std::sqrt(std::max(0.0, R2 - a * a));
          const double dth = std::max(0.0, thv - std::atan2(q, a));
          out.area += sg * (0.5 * a * q + 0.5 * R2 * dth);
          out.perimeter += sg * R * dth;
        }
      }
    }
  }
  // edges: the minimum power over the dual Voronoi edge is at the foot F if F lies on it (both
  // b >= 0), else at the nearer power centre (the smaller triangle value); vertices: at x_i if
  // x_i lies in its own cell (every a >= 0), else the smallest edge value
  std::vector<double> vert_val(vp.size(), std::numeric_limits<double>::infinity());
  std::vector<char> inside(vp.size(), 1);
  for (auto eit = rt.finite_edges_begin(); eit != rt.finite_edges_end(); ++eit) {
    const RT::Face_handle f1 = eit->first;
    const int i1 = eit->second;
    const std::uint32_t i = f1->vertex(RT::cw(i1))->info().id, j = f1->vertex(RT::ccw(i1))->info().id;
    const int norig = orig(i) + orig(j);
    if (norig == 0) continue;
    const double ex = vp[j][0] - vp[i][0], ey = vp[j][1] - vp[i][1], ee = ex * ex + ey * ey, en = std::sqrt(ee);
    const double a = (ee + vw[i] - vw[j]) / (2.0 * en);
    if (a < 0) inside[i] = 0;
    if (en - a < 0) inside[j] = 0;
    bool on_edge = true;
    double vmin = std::numeric_limits<double>::infinity();
    const RT::Face_handle f2 = f1->neighbor(i1);
    for (const auto& [fh, opp] : {std::pair{f1, i1}, std::pair{f2, f2->index(f1)}}) {
      if (rt.is_infinite(fh)) {
        on_edge = false;
        continue;
      }
      const std::uint32_t k = fh->vertex(opp)->info().id;
      const auto it = face_val.find(fh);
      const P2 V = centre(i, j, k);
      if (legs(i, j, k, V).b < 0) on_edge = false;
      if (it != face_val.end()) vmin = std::min(vmin, it->second);
    }
    const double val = on_edge ? a * a - vw[i] : vmin;
    if (val <= 1e-12 * vw[i]) chi12 -= 6L * norig;
    vert_val[i] = std::min(vert_val[i], val);
    vert_val[j] = std::min(vert_val[j], val);
  }
  for (std::size_t i = 0; i < vp.size(); ++i) {
    if (!orig(static_cast<std::uint32_t>(i))) continue;
    const double val = inside[i] ? -vw[i] : vert_val[i];
    if (val <= 1e-12 * vw[i]) chi12 += 12;
  }
  out.euler = static_cast<double>(chi12) / 12.0;
  return out;
}
}  // namespace

std::vector<Functionals2> union_of_discs_radii(const std::vector<std::array<double, 2>>& x,
                                               const std::vector<double>& radius, const std::array<double, 2>& L,
                                               const std::array<bool, 2>& periodic, const std::vector<double>& radii) {
  check_radii(radii);
  if (radius.size() != x.size()) throw std::invalid_argument("minkowski: one radius per centre");
  for (double r : radius)
    if (!(r >= 0) || !std::isfinite(r)) throw std::invalid_argument("minkowski: particle radii must be finite and >= 0");
  std::vector<Functionals2> out(radii.size());
  if (x.empty()) return out;
  for (std::size_t r = 0; r < radii.size(); ++r) {
    std::vector<double> s(radius.size());
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = radius[i] + radii[r];
    out[r] = weighted_one2(x, s, L, periodic);
  }
  return out;
}

// ---- single grains, Boolean model, effective functionals, kernels --------------------------
double mnu_ball(int nu, double R) {
  switch (nu) {
    case 0: return 4.0 * kPi * R * R * R / 3.0;
    case 1: return 4.0 * kPi * R * R;
    case 2: return 4.0 * kPi * R;
    default: return 1.0;
  }
}
double mnu_disc(int nu, double R) {
  switch (nu) {
    case 0: return kPi * R * R;
    case 1: return 2.0 * kPi * R;
    default: return 1.0;
  }
}
double boolean_phi3(int nu, double rho, double R) {
  const double eta = rho * mnu_ball(0, R), e = std::exp(-eta);
  const double c = 3.0 * kPi * kPi / 32.0;
  switch (nu) {
    case 0: return eta > 0 ? -std::expm1(-eta) / eta : 1.0;
    case 1: return e;
    case 2: return (1.0 - c * eta) * e;
    default: return (1.0 - 3.0 * eta + c * eta * eta) * e;
  }
}
double boolean_phi2(int nu, double rho, double R) {
  const double eta = rho * mnu_disc(0, R), e = std::exp(-eta);
  switch (nu) {
    case 0: return eta > 0 ? -std::expm1(-eta) / eta : 1.0;
    case 1: return e;
    default: return (1.0 - eta) * e;
  }
}
std::array<double, 4> effective3(double rho, double R, double v, double a, double h, double x) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(1.0 - v > 0) || !(rho > 0) || !(R > 0)) return {nan, nan, nan, nan};
  const double q = 1.0 - v;
  const double Vb = -std::log(q) / rho;
  const double Ab = a / (rho * q);
  const double Hb = (h / q + kPi * kPi / 32.0 * rho * rho * Ab * Ab) / rho;
  const double Xb = (x / q + rho * rho * Hb * Ab / (4.0 * kPi) - kPi / 384.0 * rho * rho * rho * Ab * Ab * Ab) / rho;
  return {Vb / mnu_ball(0, R), Ab / mnu_ball(1, R), Hb / mnu_ball(2, R), Xb};
}
std::array<double, 3> effective2(double rho, double R, double v, double p, double x) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(1.0 - v > 0) || !(rho > 0) || !(R > 0)) return {nan, nan, nan};
  const double q = 1.0 - v;
  const double Ab = -std::log(q) / rho;
  const double Pb = p / (rho * q);
  const double Xb = (x / q + rho * rho * Pb * Pb / (4.0 * kPi)) / rho;
  return {Ab / mnu_disc(0, R), Pb / mnu_disc(1, R), Xb};
}
double lens_kernel3(int nu, double x) {
  x = std::max(0.0, std::min(1.0, x));
  switch (nu) {
    case 0: return 1.0 - 1.5 * x + 0.5 * x * x * x;
    case 1: return 1.0 - x;
    case 2: return 1.0 - x + 0.5 * std::sqrt(1.0 - x * x) * std::asin(x);
    default: return 1.0;
  }
}
double lens_kernel2(int nu, double x) {
  x = std::max(0.0, std::min(1.0, x));
  switch (nu) {
    case 0: return 2.0 / kPi * (std::acos(x) - x * std::sqrt(1.0 - x * x));
    case 1: return 2.0 / kPi * std::acos(x);
    default: return 1.0;
  }
}

double gaussian_ratio(int D, int nu, double rho, double R, const std::vector<double>& g, double dr) {
  if (!(R > 0)) return 1.0;
  // Gauss-Legendre (4 points) on each bin piece inside [0, 2R]
  static const double xg[4] = {-0.8611363115940526, -0.3399810435848563, 0.3399810435848563, 0.8611363115940526};
  static const double wg[4] = {0.3478548451374538, 0.6521451548625461, 0.6521451548625461, 0.3478548451374538};
  double s = 0;
  for (std::size_t b = 0; b < g.size(); ++b) {
    const double r0 = dr * static_cast<double>(b), r1 = std::min(dr * static_cast<double>(b + 1), 2.0 * R);
    if (r0 >= 2.0 * R) break;
    const double h = g[b] - 1.0, mid = 0.5 * (r0 + r1), half = 0.5 * (r1 - r0);
    for (int q = 0; q < 4; ++q) {
      const double r = mid + half * xg[q];
      const double k = D == 3 ? lens_kernel3(nu, r / (2 * R)) : lens_kernel2(nu, r / (2 * R));
      s += wg[q] * half * (D == 3 ? r * r : r) * k * h;
    }
  }
  return 1.0 - (D == 3 ? 2.0 : 1.0) * kPi * rho * s;
}

}  // namespace modmd::minkowski
