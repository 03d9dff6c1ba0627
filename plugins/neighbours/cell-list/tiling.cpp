#include "tiling.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

namespace modmd::cells {

template <>
std::vector<Geometry<2>> geometries<2>() {
  const double s3 = std::sqrt(3.0);
  return {
      {"square", {1, 1}, {{0.5, 0.5}}},
      {"hexagonal", {1, s3}, {{0.25, 0.25}, {0.75, 0.75}}},
      // honeycomb sites: their Voronoi cells are equilateral triangles
      {"triangular", {1, s3}, {{0.25, 0.1}, {0.75, 0.2666666666666667}, {0.75, 0.6}, {0.25, 0.7666666666666667}}},
  };
}
template <>
std::vector<Geometry<3>> geometries<3>() {
  const double s3 = std::sqrt(3.0);
  return {
      {"cubic", {1, 1, 1}, {{0.5, 0.5, 0.5}}},
      // prism height = hexagon side (1/sqrt 3 for unit site spacing): equal gaps in-plane and along z
      {"hex-prism", {1, s3, 1 / s3}, {{0.25, 0.25, 0.5}, {0.75, 0.75, 0.5}}},
      {"truncated-octahedral", {1, 1, 1}, {{0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}}},
  };
}

namespace {

template <int D>
Vec<D> site(const Geometry<D>& g, const Vec<D>& A, const std::array<int, D>& cell, int b) {
  Vec<D> s;
  for (int k = 0; k < D; ++k) s[k] = (cell[k] + g.basis[static_cast<std::size_t>(b)][k]) * A[k];
  return s;
}

// Solves the D x D system M x = c (Cramer / Gauss); false if singular.
template <int D>
bool solve(std::array<Vec<D>, D> M, Vec<D> c, Vec<D>& x) {
  for (int col = 0; col < D; ++col) {
    int piv = col;
    for (int r = col + 1; r < D; ++r)
      if (std::fabs(M[r][col]) > std::fabs(M[piv][col])) piv = r;
    if (std::fabs(M[piv][col]) < 1e-12) return false;
    std::swap(M[piv], M[col]);
    std::swap(c[piv], c[col]);
    for (int r = 0; r < D; ++r) {
      if (r == col) continue;
      const double f = M[r][col] / M[col][col];
      for (int k = 0; k < D; ++k) M[r][k] -= f * M[col][k];
      c[r] -= f * c[col];
    }
  }
  for (int k = 0; k < D; ++k) x[k] = c[k] / M[k][k];
  return true;
}

// Vertices of the Voronoi cell of basis site b (in conventional cell 0) of the lattice with
// conventional edges A: intersections of D bisector planes that satisfy all bisector constraints.
template <int D>
std::vector<Vec<D>> voronoi_vertices(const Geometry<D>& g, const Vec<D>& A, int b) {
  const Vec<D> s = site<D>(g, A, {}, b);
  std::vector<Vec<D>> normal;
  std::vector<double> rhs;
  std::array<int, D> c{};
  const int range = 2, width = 2 * range + 1;
  int total = 1;
  for (int k = 0; k < D; ++k) total *= width;
  for (int o = 0; o < total; ++o) {
    int oo = o;
    for (int k = 0; k < D; ++k) {
      c[k] = oo % width - range;
      oo /= width;
    }
    for (int b2 = 0; b2 < static_cast<int>(g.basis.size()); ++b2) {
      const Vec<D> p = site<D>(g, A, c, b2);
      Vec<D> n;
      double r = 0, len2 = 0;
      for (int k = 0; k < D; ++k) {
        n[k] = p[k] - s[k];
        r += n[k] * 0.5 * (p[k] + s[k]);
        len2 += n[k] * n[k];
      }
      if (len2 < 1e-20) continue;  // the site itself
      normal.push_back(n);
      rhs.push_back(r);
    }
  }
  std::vector<Vec<D>> verts;
  const std::size_t m = normal.size();
  auto feasible = [&](const Vec<D>& x) {
    for (std::size_t q = 0; q < m; ++q) {
      double v = 0;
      for (int k = 0; k < D; ++k) v += normal[q][k] * x[k];
      if (v > rhs[q] + 1e-9) return false;
    }
    return true;
  };
  auto add = [&](const Vec<D>& x) {
    for (const auto& v : verts) {
      double d2 = 0;
      for (int k = 0; k < D; ++k) d2 += (v[k] - x[k]) * (v[k] - x[k]);
      if (d2 < 1e-18) return;
    }
    verts.push_back(x);
  };
  std::array<std::size_t, 3> idx{};
  for (idx[0] = 0; idx[0] < m; ++idx[0])
    for (idx[1] = idx[0] + 1; idx[1] < m; ++idx[1]) {
      if constexpr (D == 2) {
        Vec<D> x;
        if (solve<D>({normal[idx[0]], normal[idx[1]]}, {rhs[idx[0]], rhs[idx[1]]}, x) && feasible(x)) add(x);
      } else {
        for (idx[2] = idx[1] + 1; idx[2] < m; ++idx[2]) {
          Vec<D> x;
          if (solve<D>({normal[idx[0]], normal[idx[1]], normal[idx[2]]}, {rhs[idx[0]], rhs[idx[1]], rhs[idx[2]]}, x) &&
              feasible(x))
            add(x);
        }
      }
    }
  return verts;
}

template <int D>
std::vector<Vec<D>> shifted(std::vector<Vec<D>> v, const Vec<D>& by) {
  for (auto& x : v)
    for (int k = 0; k < D; ++k) x[k] += by[k];
  return v;
}

template <int D>
double circumradius(const std::vector<Vec<D>>& v, const Vec<D>& s) {
  double r = 0;
  for (const auto& x : v) {
    double d2 = 0;
    for (int k = 0; k < D; ++k) d2 += (x[k] - s[k]) * (x[k] - s[k]);
    r = std::max(r, std::sqrt(d2));
  }
  return r;
}

// Calls f(offset, basis2, distance between cell (0, b) and cell (offset, basis2)) for every
// cell whose sites are closer than `reach` to site b.
template <int D, class F>
void for_cells_near(const Geometry<D>& g, const Vec<D>& A, int b, double reach,
                    const std::vector<std::vector<Vec<D>>>& verts, F&& f) {
  const Vec<D> s = site<D>(g, A, {}, b);
  std::array<int, D> range;
  int total = 1;
  for (int k = 0; k < D; ++k) {
    range[k] = static_cast<int>(std::ceil(reach / A[k])) + 1;
    total *= 2 * range[k] + 1;
  }
  std::array<int, D> c;
  for (int o = 0; o < total; ++o) {
    int oo = o;
    for (int k = 0; k < D; ++k) {
      c[k] = oo % (2 * range[k] + 1) - range[k];
      oo /= 2 * range[k] + 1;
    }
    for (int b2 = 0; b2 < static_cast<int>(g.basis.size()); ++b2) {
      const Vec<D> p = site<D>(g, A, c, b2);
      double d2 = 0;
      for (int k = 0; k < D; ++k) d2 += (p[k] - s[k]) * (p[k] - s[k]);
      if (std::sqrt(d2) >= reach) continue;
      const Vec<D> shift = [&] {
        Vec<D> sh;
        const Vec<D> p0 = site<D>(g, A, {}, b2);
        for (int k = 0; k < D; ++k) sh[k] = p[k] - p0[k];
        return sh;
      }();
      const double dist = polytope_distance<D>(verts[static_cast<std::size_t>(b)],
                                               shifted<D>(verts[static_cast<std::size_t>(b2)], shift));
      f(c, b2, dist);
    }
  }
}


// One-ring scale of the unit geometry (1 / the smallest gap between cells that do not touch),
// computed once per geometry and process: it needs many exact distance computations.
template <int D>
double one_ring_scale_of(const Geometry<D>& g) {
  static std::mutex m;
  static std::map<std::string, double> cache;
  std::lock_guard<std::mutex> lock(m);
  if (auto it = cache.find(g.name); it != cache.end()) return it->second;
  std::vector<std::vector<Vec<D>>> verts;
  double rc = 0;
  for (int b = 0; b < static_cast<int>(g.basis.size()); ++b) {
    verts.push_back(voronoi_vertices<D>(g, g.conventional, b));
    rc = std::max(rc, circumradius<D>(verts.back(), site<D>(g, g.conventional, {}, b)));
  }
  double gap = std::numeric_limits<double>::infinity();
  for (int b = 0; b < static_cast<int>(g.basis.size()); ++b)
    for_cells_near<D>(g, g.conventional, b, 4 * rc, verts, [&](const std::array<int, D>&, int, double dist) {
      if (dist > 1e-9) gap = std::min(gap, dist);
    });
  return cache[g.name] = 1.0 / gap;  // unit geometry scaled by r / gap: the one ring suffices
}

// Cells along axis k for conventional cells of edge a: the periodic length divided into whole
// cells (at least one), or the open extent [lo, hi] covered with a spare cell on each side (at
// least three). A double, so that the count of a huge box or a tiny edge cannot overflow.
template <int D>
double cells_along(const Box<D>& box, int k, double lo, double hi, double a) {
  if (box.periodic(k)) return std::max(1.0, std::floor(box.length(k) / a));
  return std::max(3.0, std::ceil((hi - lo) / a) + 2);
}

template <int D>
double grid_cells(const Box<D>& box, const Vec<D>& lo, const Vec<D>& hi, const Vec<D>& edge, std::size_t sites) {
  double cells = static_cast<double>(sites);
  for (int k = 0; k < D; ++k) cells *= cells_along<D>(box, k, lo[k], hi[k], edge[k]);
  return cells;
}

// The smallest edge from a0 on at which a grid of cubic (square) cells has at most cap cells
// (the count falls as the edge grows; at an edge beyond every length and extent it is 3^D at most).
template <int D>
double coarse_edge(const Box<D>& box, const Vec<D>& lo, const Vec<D>& hi, double a0, double cap) {
  const auto fits = [&](double a) {
    Vec<D> edge;
    edge.fill(a);
    return grid_cells<D>(box, lo, hi, edge, 1) <= cap;
  };
  double below = a0, above = a0;
  while (!fits(above)) below = above, above *= 2;
  for (int halving = 0; halving < 64; ++halving) {
    const double mid = below + 0.5 * (above - below);
    if (mid <= below || mid >= above) break;  // (adjacent doubles)
    (fits(mid) ? above : below) = mid;
  }
  return above;
}

// Open-axis positions beyond +-max_coordinate would put the grid's faces beyond the doubles.
template <int D>
void check_extent(const Box<D>& box, const Vec<D>& lo, const Vec<D>& hi) {
  for (int k = 0; k < D; ++k) {
    if (box.periodic(k) || lo[k] > hi[k]) continue;  // (no particles: lo = inf, hi = -inf)
    const double far = std::fabs(lo[k]) > std::fabs(hi[k]) ? lo[k] : hi[k];
    if (!(std::fabs(far) > Tiling<D>::max_coordinate)) continue;
    char msg[200];
    std::snprintf(msg, sizeof msg, "cell-list: a particle is at %c = %g on the open axis %c; the cells cover positions "
                  "within +-%g", "xyz"[k], far, "xyz"[k], Tiling<D>::max_coordinate);
    throw std::runtime_error(msg);
  }
}

}  // namespace

// The derivation works in units of the power of two at or below the list radius: an exact
// rescaling (the same offsets at any length unit) that gives the absolute tolerances of the
// vertex and distance computations numbers of order one, whether lengths are 1e-9 or 1e9.
// Cells of one site wider than 2 r along an axis (a coarse grid) reach their partners in the
// next cell along it, as cells exactly 2 r wide do: their edges enter at 2 r, so that CGAL never
// meets lengths far beyond r (squared, they would overflow its exact number type at 1e40).
template <int D>
void Tiling<D>::derive_offsets(const Geometry<D>& g, const Vec<D>& edges, double radius) {
  const double unit = std::ldexp(1.0, std::ilogb(radius));
  const double r = radius / unit;
  Vec<D> A;
  for (int k = 0; k < D; ++k) A[k] = g.basis.size() == 1 ? std::min(edges[k] / unit, 2 * r) : edges[k] / unit;
  const int nb = static_cast<int>(g.basis.size());
  std::vector<std::vector<Vec<D>>> verts(static_cast<std::size_t>(nb));
  double rc = 0;
  for (int b = 0; b < nb; ++b) {
    verts[static_cast<std::size_t>(b)] = voronoi_vertices<D>(g, A, b);
    rc = std::max(rc, circumradius<D>(verts[static_cast<std::size_t>(b)], site<D>(g, A, {}, b)));
  }
  offsets_.assign(static_cast<std::size_t>(nb), {});
  cell_volume_ = 1;
  for (int k = 0; k < D; ++k) cell_volume_ *= edges[k];
  cell_volume_ /= nb;
  for (int b = 0; b < nb; ++b)
    for_cells_near<D>(g, A, b, r + 2 * rc + 1e-9, verts, [&](const std::array<int, D>& c, int b2, double dist) {
      if (dist < r) offsets_[static_cast<std::size_t>(b)].push_back({c, b2});
    });
  // The exact distances of a pair of cells and of its mirror image can differ in the last bit
  // (rounded vertex coordinates) where the gap equals r: keep the set symmetric (cell b2 at -d
  // from b whenever b at d from b2), so that every cell sees the same neighbours from both sides.
  for (int b = 0; b < nb; ++b)
    for (const auto& o : std::vector<Offset>(offsets_[static_cast<std::size_t>(b)])) {
      Offset m{o.d, b};
      for (int k = 0; k < D; ++k) m.d[k] = -m.d[k];
      auto& other = offsets_[static_cast<std::size_t>(o.basis)];
      if (std::none_of(other.begin(), other.end(), [&](const Offset& q) { return q.d == m.d && q.basis == m.basis; }))
        other.push_back(m);
    }
}

template <int D>
void Tiling<D>::setup(const Geometry<D>& g, double cell_size, double r, const Box<D>& box, const Vec<D>& lo,
                      const Vec<D>& hi, double pencil_particles, std::size_t particles) {
  check_extent<D>(box, lo, hi);
  // The asked cells, or beyond the cap the coarse grid: cubic (square) cells as small as the cap
  // allows, never smaller than cell_size asks.
  static const Geometry<D> simple_geometry = geometries<D>().front();
  const double cap = static_cast<double>(max_cells(particles));
  const double one_ring = one_ring_scale_of(g);
  Vec<D> edge;
  for (int k = 0; k < D; ++k) edge[k] = g.conventional[k] * one_ring * cell_size * r;
  coarse_ = grid_cells<D>(box, lo, hi, edge, g.basis.size()) > cap;
  if (coarse_)
    edge.fill(coarse_edge<D>(box, lo, hi, one_ring_scale_of(simple_geometry) * cell_size * r, cap));
  const Geometry<D>& used = coarse_ ? simple_geometry : g;
  if (used.name != geom_.name) {
    geom_ = used;
    one_ring_ = one_ring_scale_of(used);
    simple_ = used.basis.size() == 1;
  }
  Vec<D> A;
  for (int k = 0; k < D; ++k) {
    periodic_[k] = box.periodic(k);
    n_[k] = static_cast<int>(cells_along<D>(box, k, lo[k], hi[k], edge[k]));
    if (periodic_[k]) {
      A[k] = box.length(k) / n_[k];  // stretched to tile the box exactly
      origin_[k] = 0;
    } else {
      A[k] = edge[k];
      origin_[k] = lo[k] - A[k];  // one spare cell on each side: every nearest site exists
    }
  }
  if (A != derived_A_ || r != derived_r_ || used.name != derived_name_) {
    derive_offsets(used, A, r);
    derived_A_ = A;
    derived_r_ = r;
    derived_name_ = used.name;
    rel_.clear();  // force the relative stencil or the table below to be made again
    expanded_cells_ = 0;
  }
  A_ = A;
  std::size_t cells = used.basis.size();
  for (int k = 0; k < D; ++k) cells *= static_cast<std::size_t>(n_[k]);
  n_cells_ = cells;
  const auto pencils_before = pen_lo_;  // (the pencils' bounds per axis: their count too)
  make_pencils(pencil_particles, particles, r);
  if (pen_lo_ != pencils_before) {  // another numbering: stencils anew
    rel_.clear();
    expanded_cells_ = 0;
  }
  // Translation-invariant stencil when every axis is periodic and no two offsets (nor an offset
  // and its reverse) reach the same cell: then the half stencil "partner after the own cell in
  // memory order" is the same set of pairs for every cell, kept once per basis type.
  bool rel = !force_table_;
  for (int k = 0; k < D; ++k) {
    int reach = 0;
    for (const auto& offs : offsets_)
      for (const auto& o : offs) reach = std::max(reach, std::abs(o.d[k]));
    reach_[k] = reach;
    rel &= periodic_[k] && n_[k] > 2 * reach + 1;
  }
  if (rel) {
    if (!relative_ || rel_.empty() || n_ != shift_grid_) make_relative();
    relative_ = true;
    expanded_cells_ = 0;
    std::vector<Run>().swap(runs_);
    std::vector<std::uint32_t>().swap(start_);
  } else {
    relative_ = false;
    if (cells != expanded_cells_) {
      expand(box);
      expanded_cells_ = cells;
    }
  }
}

template <int D>
void Tiling<D>::make_pencils(double pencil_particles, std::size_t particles, double r) {
  parts_.fill(1);
  if (pencil_particles > 0 && particles > 0 && D > 1) {
    double volume = 1;
    for (int k = 0; k < D; ++k) volume *= n_[k] * A_[k];
    const double rho = static_cast<double>(particles) / volume;
    const double area = pencil_particles / (2.0 * r * rho);  // a slab two list radii thick
    const double width = D == 3 ? std::sqrt(area) : area;   // the widest pencil allowed
    for (int k = 0; k + 1 < D; ++k)
      parts_[k] = static_cast<int>(std::clamp(std::ceil(n_[k] * A_[k] / width), 1.0, static_cast<double>(n_[k])));
  }
  std::size_t npencils = 1;
  for (int k = 0; k < D; ++k) {
    auto& lo = pen_lo_[static_cast<std::size_t>(k)];
    auto& of = pen_of_[static_cast<std::size_t>(k)];
    lo.resize(static_cast<std::size_t>(parts_[k]) + 1);
    of.resize(static_cast<std::size_t>(n_[k]));
    for (int q = 0; q <= parts_[k]; ++q)
      lo[static_cast<std::size_t>(q)] = static_cast<int>(static_cast<long>(q) * n_[k] / parts_[k]);
    for (int q = 0; q < parts_[k]; ++q)
      for (int x = lo[static_cast<std::size_t>(q)]; x < lo[static_cast<std::size_t>(q) + 1]; ++x)
        of[static_cast<std::size_t>(x)] = q;
    wmin_[k] = n_[k] / parts_[k];
    npencils *= static_cast<std::size_t>(parts_[k]);
  }
  const std::size_t nb = geom_.basis.size();
  pen_of_pos_.resize(static_cast<std::size_t>(n_[0]) * nb);
  for (std::size_t a = 0; a < pen_of_pos_.size(); ++a) pen_of_pos_[a] = pen_of_[0][a / nb];
  pen_base_.assign(npencils + 1, 0);
  pen_shape_.assign(npencils, 0);
  for (std::size_t P = 0; P < npencils; ++P) {
    std::size_t rest = P, size = geom_.basis.size() * static_cast<std::size_t>(n_[D - 1]);
    int shape = 0;
    for (int k = 0; k + 1 < D; ++k) {
      const std::size_t q = rest % static_cast<std::size_t>(parts_[k]);
      rest /= static_cast<std::size_t>(parts_[k]);
      const auto& lo = pen_lo_[static_cast<std::size_t>(k)];
      const int w = lo[q + 1] - lo[q];
      size *= static_cast<std::size_t>(w);
      shape |= (w - wmin_[k]) << k;
    }
    pen_base_[P + 1] = pen_base_[P] + static_cast<std::uint32_t>(size);
    pen_shape_[P] = static_cast<std::uint8_t>(shape);
  }
}

template <int D>
std::uint32_t Tiling<D>::index(const std::array<int, D>& cc, int b) const {
  std::size_t local = static_cast<std::size_t>(cc[D - 1]), P = 0;
  for (int k = D - 2; k >= 0; --k) {
    const auto& lo = pen_lo_[static_cast<std::size_t>(k)];
    const auto q = static_cast<std::size_t>(pen_of_[static_cast<std::size_t>(k)][static_cast<std::size_t>(cc[k])]);
    local = local * static_cast<std::size_t>(lo[q + 1] - lo[q]) + static_cast<std::size_t>(cc[k] - lo[q]);
    P = P * static_cast<std::size_t>(parts_[k]) + q;
  }
  return pen_base_[P] + static_cast<std::uint32_t>(local * geom_.basis.size() + static_cast<std::size_t>(b));
}

template <int D>
void Tiling<D>::decode(std::uint32_t c, std::array<int, D>& cc, int& b, std::size_t& P) const {
  P = pen_base_.size() == 2
          ? 0
          : static_cast<std::size_t>(std::upper_bound(pen_base_.begin(), pen_base_.end(), c) - pen_base_.begin()) - 1;
  // 32-bit divisions (the cell count fits): this runs once per particle and build
  const std::uint32_t nb = static_cast<std::uint32_t>(geom_.basis.size());
  std::uint32_t rest = c - pen_base_[P];
  b = nb == 1 ? 0 : static_cast<int>(rest % nb);
  if (nb != 1) rest /= nb;
  std::uint32_t qrest = static_cast<std::uint32_t>(P);
  for (int k = 0; k + 1 < D; ++k) {
    const std::uint32_t q = qrest % static_cast<std::uint32_t>(parts_[k]);
    qrest /= static_cast<std::uint32_t>(parts_[k]);
    const auto& lo = pen_lo_[static_cast<std::size_t>(k)];
    const std::uint32_t w = static_cast<std::uint32_t>(lo[q + 1] - lo[q]);
    const std::uint32_t quot = rest / w;
    cc[k] = lo[q] + static_cast<int>(rest - quot * w);
    rest = quot;
  }
  cc[D - 1] = static_cast<int>(rest);
}

template <int D>
void Tiling<D>::make_relative() {
  const int nb = static_cast<int>(geom_.basis.size());
  rel_.assign(static_cast<std::size_t>(nb), {});
  max_runs_ = 0;
  for (int b = 0; b < nb; ++b) {
    // (row displacement, in-row offset) of the half stencil, in memory order
    std::vector<std::pair<std::array<int, D>, int>> entries;
    for (const auto& off : offsets_[static_cast<std::size_t>(b)]) {
      std::array<int, D> row = off.d;
      row[0] = 0;
      const int q = off.d[0] * nb + off.basis - b;
      // memory order: the highest axis is the most significant, the in-row offset the least
      int sign = 0;
      for (int k = D - 1; k >= 1 && sign == 0; --k) sign = (row[k] > 0) - (row[k] < 0);
      if (sign > 0 || (sign == 0 && q >= 0)) entries.push_back({row, q});
    }
    std::sort(entries.begin(), entries.end(), [](const auto& x, const auto& y) {
      for (int k = D - 1; k >= 1; --k)
        if (x.first[k] != y.first[k]) return x.first[k] < y.first[k];
      return x.second < y.second;
    });
    entries.erase(std::unique(entries.begin(), entries.end()), entries.end());
    auto& out = rel_[static_cast<std::size_t>(b)];
    for (const auto& e : entries) {
      if (!out.empty() && out.back().d == e.first && out.back().hi + 1 == e.second) out.back().hi = e.second;
      else out.push_back({e.first, e.second, e.second});
    }
    // the first range is the own row from the own cell on (offset 0 is always in the stencil)
    if (out.empty() || out.front().lo != 0)
      throw std::logic_error("cell tiling: the half stencil does not start at the own cell");
    // a range may wrap around the row once, and each piece may cross pencil faces: at most a
    // run per cell, plus the wrap
    std::size_t bound = 0;
    for (const RowRange& r : out) bound += pen_base_.size() == 2 ? 2 : static_cast<std::size_t>(r.hi - r.lo + 2);
    max_runs_ = std::max(max_runs_, bound);
  }
  // cells at least reach_ from every face of their pencil: every range is the own index plus a
  // constant (the rows displaced by the widths of the pencil's shape)
  const std::size_t shapes = std::size_t{1} << (D - 1);
  shift_.assign(shapes, std::vector<std::vector<std::array<std::int64_t, 2>>>(static_cast<std::size_t>(nb)));
  for (std::size_t shape = 0; shape < shapes; ++shape)
    for (int b = 0; b < nb; ++b)
      for (const RowRange& r : rel_[static_cast<std::size_t>(b)]) {
        std::array<std::int64_t, D> w;
        for (int k = 0; k < D; ++k) w[k] = k + 1 < D ? wmin_[k] + static_cast<int>((shape >> k) & 1) : n_[k];
        std::int64_t row = 0;
        for (int k = D - 1; k >= 1; --k) row = row * w[k] + r.d[k];
        row *= w[0] * nb;
        shift_[shape][static_cast<std::size_t>(b)].push_back({row + r.lo, row + r.hi});
      }
  shift_grid_ = n_;
}

template <int D>
const Run* Tiling<D>::stencil(std::uint32_t c, Run* out, std::size_t& n) const {
  if (!relative_) {
    n = start_[c + 1] - start_[c];
    return runs_.data() + start_[c];
  }
  std::array<int, D> cc;
  int b;
  std::size_t P;
  decode(c, cc, b, P);
  bool interior = true;
  for (int k = 0; k + 1 < D; ++k) {  // at least reach_ from the faces of its pencil
    const auto& lo = pen_lo_[static_cast<std::size_t>(k)];
    const auto q = static_cast<std::size_t>(pen_of_[static_cast<std::size_t>(k)][static_cast<std::size_t>(cc[k])]);
    interior &= cc[k] - lo[q] >= reach_[k] && cc[k] + reach_[k] < lo[q + 1];
  }
  interior &= cc[D - 1] >= reach_[D - 1] && cc[D - 1] + reach_[D - 1] < n_[D - 1];
  if (interior) {
    const auto& sh = shift_[pen_shape_[P]][static_cast<std::size_t>(b)];
    const std::int64_t ci = c;
    for (std::size_t q = 0; q < sh.size(); ++q)
      out[q] = {static_cast<std::uint32_t>(ci + sh[q][0]), static_cast<std::uint32_t>(ci + sh[q][1])};
    n = sh.size();
    return out;
  }
  const long nb = static_cast<long>(geom_.basis.size());
  const long W = static_cast<long>(n_[0]) * nb;  // cells per row
  const long own = static_cast<long>(cc[0]) * nb + static_cast<long>(b);
  const bool one_pencil = pen_base_.size() == 2;
  std::size_t m = 0;
  for (const RowRange& r : rel_[static_cast<std::size_t>(b)]) {
    std::array<int, D> rc{};  // the row's coordinates (axis 0: set per piece)
    long row = 0;             // (one pencil) index of the row's first cell
    for (int k = D - 1; k >= 1; --k) {
      int ck = cc[k] + r.d[k];
      if (ck < 0) ck += n_[k];
      else if (ck >= n_[k]) ck -= n_[k];
      rc[k] = ck;
      row = row * n_[k] + ck;
    }
    row *= W;
    // pencils: the row's pencil coordinates on axes 1 .. D-2 and its local row index in them
    std::size_t prow = 0;
    long lrow = rc[D - 1];
    if (!one_pencil)
      for (int k = D - 2; k >= 1; --k) {
        const int* lo = pen_lo_[static_cast<std::size_t>(k)].data();
        const int q = pen_of_[static_cast<std::size_t>(k)][static_cast<std::size_t>(rc[k])];
        lrow = lrow * (lo[q + 1] - lo[q]) + (rc[k] - lo[q]);
        prow = prow * static_cast<std::size_t>(parts_[k]) + static_cast<std::size_t>(q);
      }
    // in-row positions a..e (within [0, W)) as runs: split where the row crosses a pencil face
    auto emit = [&](long a, long e) {
      if (one_pencil) {
        out[m++] = {static_cast<std::uint32_t>(row + a), static_cast<std::uint32_t>(row + e)};
        return;
      }
      const int* lo0 = pen_lo_[0].data();
      const int* of0 = pen_of_pos_.data();
      while (a <= e) {
        const int q = of0[a];
        const long x0 = static_cast<long>(lo0[q]) * nb, x1 = static_cast<long>(lo0[q + 1]) * nb;
        const long end = std::min(e, x1 - 1);
        const std::uint32_t first = pen_base_[prow * static_cast<std::size_t>(parts_[0]) + static_cast<std::size_t>(q)] +
                                    static_cast<std::uint32_t>(lrow * (x1 - x0) + (a - x0));
        out[m++] = {first, first + static_cast<std::uint32_t>(end - a)};
        a = end + 1;
      }
    };
    const long p0 = own + r.lo, p1 = own + r.hi;  // within (-W, 2W): one wrap at most
    if (p0 >= 0 && p1 < W) {
      emit(p0, p1);
    } else if (p0 < 0) {
      emit(p0 + W, std::min(p1 + W, W - 1));
      if (p1 >= 0) emit(0, p1);
    } else {  // p1 >= W
      if (p0 < W) emit(p0, W - 1);
      emit(std::max(p0 - W, 0L), p1 - W);
    }
  }
  n = m;
  return out;
}

template <int D>
void Tiling<D>::expand(const Box<D>&) {
  start_.assign(n_cells_ + 1, 0);
  runs_.clear();
  std::vector<std::uint32_t> nbrs;
  for (std::size_t c = 0; c < n_cells_; ++c) {
    std::array<int, D> cc;
    int b;
    std::size_t P;
    decode(static_cast<std::uint32_t>(c), cc, b, P);
    nbrs.clear();
    for (const auto& off : offsets_[static_cast<std::size_t>(b)]) {
      std::array<int, D> c2;
      bool ok = true;
      for (int k = 0; k < D; ++k) {
        int ck = cc[k] + off.d[k];
        if (ck < 0 || ck >= n_[k]) {
          if (!periodic_[k]) {
            ok = false;
            break;
          }
          ck = ((ck % n_[k]) + n_[k]) % n_[k];
        }
        c2[k] = ck;
      }
      if (!ok) continue;
      const std::size_t i2 = index(c2, off.basis);
      if (i2 >= c) nbrs.push_back(static_cast<std::uint32_t>(i2));
    }
    std::sort(nbrs.begin(), nbrs.end());
    nbrs.erase(std::unique(nbrs.begin(), nbrs.end()), nbrs.end());
    for (std::size_t q = 0; q < nbrs.size(); ++q) {
      if (start_[c] < runs_.size() && runs_.back().last + 1 == nbrs[q])
        runs_.back().last = nbrs[q];
      else
        runs_.push_back({nbrs[q], nbrs[q]});
    }
    start_[c + 1] = static_cast<std::uint32_t>(runs_.size());
    if (c == 0) runs_.reserve(runs_.size() * n_cells_ + n_cells_);  // every cell has about as many runs
  }
  runs_.shrink_to_fit();
  max_runs_ = 0;
  for (std::size_t c = 0; c < n_cells_; ++c) max_runs_ = std::max<std::size_t>(max_runs_, start_[c + 1] - start_[c]);
}

template <int D>
std::uint32_t Tiling<D>::cell_of(const Vec<D>& x) const {
  std::array<int, D> i;
  for (int k = 0; k < D; ++k)
    i[k] = std::clamp(static_cast<int>(std::floor((x[k] - origin_[k]) / A_[k])), 0, n_[k] - 1);
  const std::size_t nb = geom_.basis.size();
  if (simple_) return index(i, 0);
  // nearest site among the 3^D surrounding conventional cells
  double best = std::numeric_limits<double>::infinity();
  std::array<int, D> best_c = i;
  int best_b = 0;
  int total = 1;
  for (int k = 0; k < D; ++k) total *= 3;
  for (int o = 0; o < total; ++o) {
    int oo = o;
    std::array<int, D> c, cw;
    bool ok = true;
    for (int k = 0; k < D; ++k) {
      c[k] = i[k] + oo % 3 - 1;
      oo /= 3;
      int ck = c[k];
      if (ck < 0 || ck >= n_[k]) {
        if (!periodic_[k]) {
          ok = false;
          break;
        }
        ck = ((ck % n_[k]) + n_[k]) % n_[k];
      }
      cw[k] = ck;
    }
    if (!ok) continue;
    for (std::size_t b = 0; b < nb; ++b) {
      double d2 = 0;
      for (int k = 0; k < D; ++k) {
        const double s = origin_[k] + (c[k] + geom_.basis[b][k]) * A_[k];
        d2 += (x[k] - s) * (x[k] - s);
      }
      if (d2 < best) {
        best = d2;
        best_c = cw;
        best_b = static_cast<int>(b);
      }
    }
  }
  return index(best_c, best_b);
}

template <int D>
double Tiling<D>::mean_half_stencil() const {
  std::size_t total = 0;
  if (relative_) {  // the same for every cell of a basis type; the types are equally many
    for (const auto& rows : rel_)
      for (const auto& r : rows) total += static_cast<std::size_t>(r.hi - r.lo + 1);
    return rel_.empty() ? 0.0 : static_cast<double>(total) / static_cast<double>(rel_.size());
  }
  for (const auto& r : runs_) total += r.last - r.first + 1;
  return n_cells_ ? static_cast<double>(total) / static_cast<double>(n_cells_) : 0.0;
}

template class Tiling<2>;
template class Tiling<3>;

}  // namespace modmd::cells
