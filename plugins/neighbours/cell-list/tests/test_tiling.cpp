// The cell tiling's translation-invariant ("relative") half stencil against the per-cell table
// it replaces in periodic boxes, and against an independent reference for cubic / square cells:
// two cells of a periodic grid of equal boxes are neighbours iff the minimum-image gap between
// the boxes (per axis max(0, |dk| - 1) cell widths) is below the list radius. Every unordered pair
// of neighbouring cells must appear exactly once (the own cell once), in both modes, and the
// first run of every cell must start at the cell itself (the builder relies on it).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "tiling.hpp"

using namespace modmd;
using namespace modmd::cells;

namespace {

// every (smaller, larger) cell pair the stencils visit, sorted, with repetitions
template <int D>
std::vector<std::uint64_t> cell_pairs(const Tiling<D>& t) {
  std::vector<std::uint64_t> out;
  std::vector<Run> runs(t.max_runs());
  for (std::uint32_t c = 0; c < t.cells(); ++c) {
    std::size_t n = 0;
    const Run* run = t.stencil(c, runs.data(), n);
    REQUIRE(n >= 1);
    REQUIRE(n <= t.max_runs());
    CHECK(run[0].first == c);
    for (std::size_t q = 0; q < n; ++q)
      for (std::uint32_t c2 = run[q].first; c2 <= run[q].last; ++c2)
        out.push_back(std::uint64_t{std::min(c, c2)} << 32 | std::max(c, c2));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// L: box lengths, grown by 3/2 per geometry until its cells are few enough for the relative mode;
// pencil_particles > 0: the cells numbered in pencils (at unit density)
template <int D>
void compare_modes(const std::array<double, D>& L0, double cell_size, double r, double pencil_particles = 0) {
  std::array<bool, D> periodic;
  periodic.fill(true);
  for (const auto& g : geometries<D>()) {
    INFO("geometry " << g.name << " cell_size " << cell_size << " r " << r << " pencil_particles " << pencil_particles);
    Tiling<D> rel, table;
    table.use_table(true);
    Box<D> box(L0, periodic);
    auto volume = [](const Box<D>& b) {
      double v = 1;
      for (int k = 0; k < D; ++k) v *= b.length(k);
      return static_cast<std::size_t>(v);
    };
    for (int grow = 0; grow < 4; ++grow) {
      rel.setup(g, cell_size, r, box, Vec<D>{}, box.lengths(), pencil_particles, volume(box));
      if (rel.relative()) break;
      Vec<D> L = box.lengths();
      for (auto& l : L) l *= 1.5;
      box = Box<D>(L, periodic);
    }
    table.setup(g, cell_size, r, box, Vec<D>{}, box.lengths(), pencil_particles, volume(box));
    REQUIRE(rel.relative());
    CHECK(rel.pencils() == table.pencils());
    if (pencil_particles > 0) CHECK(rel.pencils() > 1);
    // every cell index once: index() is a bijection of (grid coordinates, basis site)
    std::vector<int> hit(rel.cells(), 0);
    std::array<int, D> cc{};
    const int nb = static_cast<int>(g.basis.size());
    for (bool more = true; more;) {
      for (int b = 0; b < nb; ++b) ++hit.at(rel.index(cc, b));
      int k = 0;
      while (k < D && ++cc[k] == rel.grid()[k]) cc[k++] = 0;
      more = k < D;
    }
    CHECK(std::count(hit.begin(), hit.end(), 1) == static_cast<long>(rel.cells()));
    REQUIRE_FALSE(table.relative());
    CHECK(rel.table_bytes() == 0);
    CHECK(table.table_bytes() > 0);
    REQUIRE(rel.cells() == table.cells());
    const auto a = cell_pairs(rel), b = cell_pairs(table);
    CHECK(a.size() == b.size());
    CHECK(a == b);
    CHECK(std::adjacent_find(a.begin(), a.end()) == a.end());  // no pair twice
    CHECK(rel.mean_half_stencil() == doctest::Approx(table.mean_half_stencil()).epsilon(1e-12));
  }
}

}  // namespace

TEST_CASE("relative stencil = per-cell table, every geometry, periodic boxes") {
  for (double cs : {1.0 / 3.0, 0.5, 1.0}) {
    compare_modes<3>({31.0, 29.5, 30.0}, cs, 2.8);
    compare_modes<2>({41.0, 37.5}, cs, 2.8);
  }
  // cells numbered in pencils: 2 x 2 (mostly interior cells) and ~10 x 10 pencils (about as
  // wide as the stencil's reach: the rows split at pencil faces)
  for (double pp : {1500.0, 50.0}) {
    compare_modes<3>({31.0, 29.5, 30.0}, 1.0 / 3.0, 2.8, pp);
    compare_modes<2>({41.0, 37.5}, 1.0 / 3.0, 2.8, pp / 10);
  }
}

TEST_CASE("cubic and square cells: the stencil is the set of cells within the list radius") {
  const double r = 2.8;
  for (double pp : {0.0, 300.0})
  for (double cs : {1.0 / 3.0, 0.5}) {
    Box<3> box(Vec<3>{17.0, 15.0, 16.0}, {true, true, true});
    Tiling<3> t;
    t.setup(geometries<3>().front(), cs, r, box, Vec<3>{}, box.lengths(), pp, 17 * 15 * 16);
    REQUIRE(t.relative());
    CHECK((t.pencils() > 1) == (pp > 0));
    const auto got = cell_pairs(t);
    const auto& n = t.grid();
    std::array<double, 3> w;
    for (int k = 0; k < 3; ++k) w[k] = box.length(k) / n[k];
    std::vector<std::uint64_t> want;
    const auto idx = [&](int x, int y, int z) { return t.index({x, y, z}, 0); };
    for (int z = 0; z < n[2]; ++z)
      for (int y = 0; y < n[1]; ++y)
        for (int x = 0; x < n[0]; ++x)
          for (int z2 = 0; z2 < n[2]; ++z2)
            for (int y2 = 0; y2 < n[1]; ++y2)
              for (int x2 = 0; x2 < n[0]; ++x2) {
                const std::uint32_t a = idx(x, y, z), b = idx(x2, y2, z2);
                if (b < a) continue;
                const int d[3] = {x2 - x, y2 - y, z2 - z};
                double g2 = 0;
                for (int k = 0; k < 3; ++k) {
                  int dk = std::abs(d[k]);
                  dk = std::min(dk, n[k] - dk);  // minimum image
                  const double gap = std::max(0, dk - 1) * w[k];
                  g2 += gap * gap;
                }
                if (std::sqrt(g2) < r) want.push_back(std::uint64_t{a} << 32 | b);
              }
    INFO("cell_size " << cs << " grid " << n[0] << "x" << n[1] << "x" << n[2] << " pencils " << t.pencils());
    if (pp == 0) CHECK(idx(1, 2, 3) == static_cast<std::uint32_t>((3 * n[1] + 2) * n[0] + 1));  // the grid order
    std::sort(want.begin(), want.end());
    CHECK(got.size() == want.size());
    CHECK(got == want);
  }
}

TEST_CASE("boxes too small for distinct offsets, and open axes, keep the per-cell table") {
  const auto cubic = geometries<3>().front();
  Box<3> small(Vec<3>{6.0, 6.0, 6.0}, {true, true, true});
  Tiling<3> t;
  t.setup(cubic, 1.0 / 3.0, 2.8, small, Vec<3>{}, small.lengths());
  CHECK_FALSE(t.relative());
  Box<3> open(Vec<3>{30.0, 30.0, 30.0}, {true, true, false});
  t.setup(cubic, 1.0 / 3.0, 2.8, open, Vec<3>{0, 0, 0}, Vec<3>{30, 30, 30});
  CHECK_FALSE(t.relative());
  // and back to a large periodic box: relative again, the table freed
  Box<3> big(Vec<3>{30.0, 30.0, 30.0}, {true, true, true});
  t.setup(cubic, 1.0 / 3.0, 2.8, big, Vec<3>{}, big.lengths());
  CHECK(t.relative());
  CHECK(t.table_bytes() == 0);
}

namespace {

// Grid coordinates of every cell index (index() is a bijection, checked above).
template <int D>
std::vector<std::array<int, D>> coordinates_of_cells(const Tiling<D>& t) {
  std::vector<std::array<int, D>> at(t.cells());
  std::array<int, D> cc{};
  for (bool more = true; more;) {
    at[t.index(cc, 0)] = cc;
    int k = 0;
    while (k < D && ++cc[k] == t.grid()[k]) cc[k++] = 0;
    more = k < D;
  }
  return at;
}

// The coarse grid of box (extent [0, L) on open axes) for `particles` particles: within the cap
// and using at least 1/2^D of it, cubic (square) cells at least r wide, and as stencils exactly
// the one ring: every pair of cells at most one cell apart on every axis (minimum image on
// periodic ones), each once. Positions across the box land in the cell that holds them.
template <int D>
void check_coarse(const Box<D>& box, double r, std::size_t particles) {
  Tiling<D> t;
  Vec<D> lo{}, hi = box.lengths();
  t.setup(geometries<D>().front(), 1.0 / 3.0, r, box, lo, hi, 65536, particles);
  const std::size_t cap = Tiling<D>::max_cells(particles);
  REQUIRE(t.coarse());
  CHECK(t.cells() <= cap);
  CHECK(t.cells() * (std::size_t{1} << D) > cap);
  for (int k = 0; k < D; ++k) CHECK(t.conventional_cell()[k] >= r);
  const auto at = coordinates_of_cells(t);
  double ordered = 1;  // pairs (a, b), a == b included, at most one cell apart on every axis
  for (int k = 0; k < D; ++k) {
    const double n = t.grid()[k];  // (periodic and 1 or 2 wide: the neighbours coincide)
    ordered *= box.periodic(k) ? n * std::min(n, 3.0) : 3 * n - 2;
  }
  const auto pairs = cell_pairs(t);
  CHECK(static_cast<double>(pairs.size()) == (ordered + static_cast<double>(t.cells())) / 2);
  CHECK(std::adjacent_find(pairs.begin(), pairs.end()) == pairs.end());
  std::size_t far = 0;
  for (const std::uint64_t p : pairs) {
    const auto& a = at[p >> 32];
    const auto& b = at[p & 0xffffffffu];
    for (int k = 0; k < D; ++k) {
      int d = std::abs(a[k] - b[k]);
      if (box.periodic(k)) d = std::min(d, t.grid()[k] - d);
      far += d > 1;
    }
  }
  CHECK(far == 0);
  for (double u : {0.0, 1e-300, 0.25, 0.5, 0.999999}) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = u * box.length(k);
    const std::uint32_t c = t.cell_of(x);
    REQUIRE(c < t.cells());
    for (int k = 0; k < D; ++k) {
      const double a = t.origin()[k] + at[c][k] * t.conventional_cell()[k];
      CHECK(x[k] >= a);
      CHECK(x[k] <= a + t.conventional_cell()[k]);
    }
  }
}

}  // namespace

TEST_CASE("boxes beyond the cap: a coarse grid within it, the one ring as stencil") {
  // Ten particles in boxes of 1e4 (1.2e12 cells of r/3 asked for), 1e40 and 1e300 (cell counts
  // beyond int, cells whose lengths squared overflow), periodic and with open axes, 2D and 3D;
  // and 20000 particles in a box of 1e4 (the cap grows with the particles).
  for (double L : {1e4, 1e40, 1e300})
    for (bool periodic : {true, false}) {
      INFO("L " << L << (periodic ? " periodic" : " open x"));
      std::array<bool, 3> p3{periodic, true, true};
      std::array<bool, 2> p2{periodic, true};
      check_coarse<3>(Box<3>(Vec<3>{L, 0.7 * L, 1.3 * L}, p3), 2.8, 10);
      check_coarse<2>(Box<2>(Vec<2>{L, 0.7 * L}, p2), 2.8, 10);
    }
  check_coarse<3>(Box<3>(Vec<3>{1e4, 1e4, 1e4}, {true, true, true}), 2.8, 20000);
  // a box long on one axis only: one cell across each short axis
  check_coarse<3>(Box<3>(Vec<3>{1e40, 6.0, 6.0}, {true, true, true}), 2.8, 10);
  // every geometry: beyond the cap the cells are cubes (squares)
  for (const auto& g : geometries<3>()) {
    Tiling<3> t;
    Box<3> box(Vec<3>{1e40, 1e40, 1e40}, {true, true, true});
    t.setup(g, 1.0 / 3.0, 2.8, box, Vec<3>{}, box.lengths(), 65536, 10);
    CHECK(t.coarse());
    CHECK(t.simple());
    CHECK(t.cells() <= Tiling<3>::max_cells(10));
  }
}

TEST_CASE("boxes within the cap keep the cells they ask for: in.lj, 10^7 atoms at liquid density") {
  const double r = 2.8;
  for (std::size_t n : {std::size_t{32000}, std::size_t{10000000}}) {
    const double L = std::cbrt(static_cast<double>(n) / 0.8442);
    Box<3> box(Vec<3>{L, L, L}, {true, true, true});
    for (const auto& g : geometries<3>()) {
      INFO(n << " atoms, " << g.name);
      Tiling<3> t;
      t.setup(g, 1.0 / 3.0, r, box, Vec<3>{}, box.lengths(), 65536, n);
      CHECK_FALSE(t.coarse());
      CHECK(t.basis_count() == g.basis.size());
      std::size_t asked = g.basis.size();  // cells of the geometry at cell_size 1/3, stretched to divide L
      for (int k = 0; k < 3; ++k)
        asked *= static_cast<std::size_t>(std::floor(L / (g.conventional[k] * t.one_ring_scale() * r / 3.0)));
      CHECK(t.cells() == asked);
    }
  }
}

TEST_CASE("lengths in any unit: the stencils at r = 2.8e-9 and 2.8e9 are those at 2.8") {
  // (In absolute units the vertex tolerances of 1e-9 would exceed cells of 1e-9: CGAL then runs
  // for many minutes.)
  // (3D cells with a basis at 1e-9 only: their derivation takes a second each)
  const double r = 2.8;
  for (double unit : {1e-9, 1e9}) {
    for (const auto& g : geometries<3>()) {
      if (unit > 1 && g.basis.size() > 1) continue;
      INFO(g.name << " unit " << unit);
      Box<3> box(Vec<3>{31.0, 29.5, 30.0}, {true, true, true}), scaled(Vec<3>{31.0 * unit, 29.5 * unit, 30.0 * unit}, {true, true, true});
      Tiling<3> a, b;
      a.setup(g, 1.0 / 3.0, r, box, Vec<3>{}, box.lengths(), 65536, 1000);
      b.setup(g, 1.0 / 3.0, r * unit, scaled, Vec<3>{}, scaled.lengths(), 65536, 1000);
      REQUIRE(a.grid() == b.grid());
      CHECK(cell_pairs(a) == cell_pairs(b));
    }
    for (const auto& g : geometries<2>()) {
      INFO(g.name << " unit " << unit);
      Box<2> box(Vec<2>{41.0, 37.5}, {true, true}), scaled(Vec<2>{41.0 * unit, 37.5 * unit}, {true, true});
      Tiling<2> a, b;
      a.setup(g, 1.0 / 3.0, r, box, Vec<2>{}, box.lengths(), 65536, 1000);
      b.setup(g, 1.0 / 3.0, r * unit, scaled, Vec<2>{}, scaled.lengths(), 65536, 1000);
      REQUIRE(a.grid() == b.grid());
      CHECK(cell_pairs(a) == cell_pairs(b));
    }
  }
}

TEST_CASE("open axes: positions within +-2^1020 are tiled, beyond it an error naming the axis") {
  Box<3> box(Vec<3>{10.0, 10.0, 10.0}, {true, false, true});
  Tiling<3> t;
  const double m = Tiling<3>::max_coordinate;
  t.setup(geometries<3>().front(), 1.0 / 3.0, 2.8, box, Vec<3>{0, -m, 0}, Vec<3>{10, m, 10}, 65536, 2);
  CHECK(t.coarse());
  for (double y : {-m, 0.0, m}) CHECK(t.cell_of(Vec<3>{5, y, 5}) < t.cells());
  CHECK(t.cell_of(Vec<3>{5, -m, 5}) != t.cell_of(Vec<3>{5, m, 5}));
  CHECK_THROWS_WITH_AS(t.setup(geometries<3>().front(), 1.0 / 3.0, 2.8, box, Vec<3>{0, 1, 0}, Vec<3>{10, 1e308, 10}),
                       doctest::Contains("at y = 1e+308 on the open axis y"), std::runtime_error);
}
