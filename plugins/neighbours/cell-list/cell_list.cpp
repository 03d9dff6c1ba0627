// Linked cells building a half Verlet list with a skin (docs/cell-geometries.md). Cells of side
// >= (r_c + skin) / 3, so every partner within the list radius lies within three cells; each
// unordered pair of cells is visited once (from the lower cell index), each pair of particles
// within one cell once (i < j). The list is rebuilt when a pair closer than the cutoff is
// missing from it (rebuild = "exact": checked only for the particles that moved more than
// skin/2 since the last build, list_still_exact) or as soon as some particle has moved more
// than skin/2 (rebuild = "half-skin": then no pair can have come from beyond the list radius).
#include <algorithm>
#include <cmath>
#include <limits>
#include <array>
#include <cstdio>
#include <cstring>
#include <modmd/memory.hpp>
#include <modmd/parallel.hpp>
#include <modmd/plugin.hpp>

#include "tiling.hpp"

#include <modmd/pair_list.hpp>

#include "avx512.hpp"

namespace {
using namespace modmd;

// At cell_size 1 the cells touching a cell already hold every partner; larger cells only add
// candidates. The bound keeps the edges of cells with a basis within about 100 list radii, where
// the stencil's derivation (Voronoi vertices within absolute tolerances) holds.
constexpr double max_cell_size = 16;

template <int D>
class CellList final : public NeighbourFinder<D> {
 public:
  explicit CellList(const Params& p)
      : skin_(p.number("skin")),
        cell_size_(p.number("cell_size")),
        cells_mode_(p.string("mode") == "cells"),
        compact_mode_(p.string("compact")),
        sort_every_(p.integer("sort_every")),
        exact_rebuild_(p.string("rebuild") == "exact"),
        pencil_particles_(p.number("pencil_particles")) {
    const std::string name = p.has("geometry") ? p.string("geometry") : cells::geometries<D>().front().name;
    std::string known;
    for (const auto& g : cells::geometries<D>()) {
      if (g.name == name) geometry_ = g;
      known += (known.empty() ? "" : ", ") + g.name;
    }
    if (geometry_.name.empty())
      throw ParamError("geometry", "'" + name + "' is not a " + std::to_string(D) + "D cell geometry; choose one of " + known);
    if (cells_mode_) skin_ = 0;  // pairs from the cells at every evaluation: no skin needed
    check_cell_size(cell_size_);
  }

  // A cell's stencil holds the cells within the list radius of it: about (2 / cell_size + 1)^D
  // (cell_size is in units of the one-ring size, so for every geometry). Beyond max_stencil
  // cells, deriving and walking the stencils costs more than the candidates it saves.
  static constexpr double max_stencil = 65536;
  static void check_cell_size(double cell_size) {
    const double stencil = std::pow(2.0 / cell_size + 1.0, D);
    if (stencil <= max_stencil) return;
    const double smallest = std::ceil(2.0 / (std::pow(max_stencil, 1.0 / D) - 1.0) * 1e4) / 1e4;
    char msg[200];
    std::snprintf(msg, sizeof msg, "%g gives stencils of about %.3g cells, more than the %g supported in %dD: use "
                  "cell_size >= %g", cell_size, stencil, max_stencil, D, smallest);
    throw ParamError("cell_size", msg);
  }

  double setup(const SetupContext<D>& ctx, double cutoff) override {
    threads_ = ctx.threads.count;
    cutoff_ = cutoff;
    list_.radius = cutoff + skin_;
    return list_.radius;
  }
  // "auto": the compact form from compact_from particles on. Measured (docs/performance.md): on
  // in.lj (32,000 atoms) it is as fast as the plain form within the noise; it saves 80 bytes per
  // atom, which matters only for large systems.
  static constexpr std::size_t compact_from = 100000;
  static constexpr std::size_t keep_through_sort = std::size_t{32} << 20;  // bytes, see sort_order
  bool want_compact(std::size_t n) const {
    return compact_mode_ == "always" || (compact_mode_ == "auto" && n >= compact_from);
  }

  bool needs_rebuild(const Particles<D>& p, const Box<D>& box) override {
    if (cells_mode_ || !built_ || p.generation() != generation_ || box.lengths() != box_.lengths()) return true;
    const std::size_t n = p.size();
    if (position_.size() != n) return true;
    // One pass: the largest displacement since the build, and (rebuild = "exact") the movers,
    // the particles that moved more than skin/2.
    const double h2 = 0.25 * skin_ * skin_;
    const std::size_t cap = exact_rebuild_ ? 64 + n / 256 : 0;  // movers worth examining (else: rebuild)
    bool over = false;
    const double m2 = scan_displacements(p, box, h2 * (1 - 1e-9), cap, over);  // (movers: leaning towards more)
    if (m2 <= h2) return false;  // no pair can have closed the skin
    if (!exact_rebuild_ || over) return true;
    auto& all = movers_[0];
    for (std::size_t t = 1; t < movers_.size(); ++t) all.insert(all.end(), movers_[t].begin(), movers_[t].end());
    if (all.size() > cap) return true;
    return !list_still_exact(p, box, std::sqrt(m2), all);
  }
  // Some particle moved more than `limit` since the last build.
  bool moved_too_far(const Particles<D>& p, const Box<D>& box, double limit) {
    if (position_.size() != p.size()) return true;
    bool over = false;
    return scan_displacements(p, box, std::numeric_limits<double>::infinity(), 0, over) > limit * limit;
  }
  // One pass over the displacements since the last build (position_ is sized): returns the
  // largest square (the same for every thread count); with cap > 0 also the particles whose
  // square exceeds big2, thread t those of its range into movers_[t], up to cap each (over:
  // there were more). movers_ gets one entry per thread.
  double scan_displacements(const Particles<D>& p, const Box<D>& box, double big2, std::size_t cap, bool& over) {
    const std::size_t n = p.size();
    // the positions at the last build are the builder's cell-ordered copy: xs_[k][position_[i]]
    const Vec<D>* x = p.x.data();
    const std::uint32_t* pos = position_.data();
    std::array<const double*, D> xs;
    for (int k = 0; k < D; ++k) xs[k] = xs_[k].data();
    const int T = n >= 8192 ? threads_ : 1;
    movers_.resize(static_cast<std::size_t>(T));
    double m2 = 0;
    bool more = false;
#pragma omp parallel num_threads(T) if (T > 1) reduction(max : m2) reduction(|| : more)
    {
      const int t = T > 1 ? thread_index() : 0;
      auto& mv = movers_[static_cast<std::size_t>(t)];
      mv.clear();
      std::size_t i0, i1;
      thread_range(n, t, T, i0, i1);
      for (std::size_t i = i0; i < i1; ++i) {
        Vec<D> x0;
        for (int k = 0; k < D; ++k) x0[k] = xs[k][pos[i]];
        const Vec<D> d = box.displacement(x[i], x0);
        const double d2 = dot<D>(d, d);
        m2 = std::max(m2, d2);
        if (d2 > big2) [[unlikely]] {
          if (mv.size() < cap) mv.push_back(static_cast<std::uint32_t>(i));
          else more = true;
        }
      }
    }
    over = more;
    return m2;
  }

  // The exact rebuild test (rebuild = "exact"), once some particle has moved more than skin/2
  // (dmax: the largest displacement since the build): does the list still hold every pair now
  // closer than the cutoff r_c, each with an image the force loops get right? A pair missing
  // from the list was at least r = r_c + skin apart at the build, so it is closer than r_c now
  // only if its displacements add up to more than the skin; and a pair listed as plain (no
  // minimum image) can have a nearer image now only then too (the box is at least 2 r long).
  // Either way one of the two has moved more than skin/2: a "mover". So each mover's present
  // neighbours within r_c are looked up in the build's cells (each within r_c + dmax of the
  // mover's present position at the build) and checked: closer than r at the build (then the
  // build listed the pair), and if listed plain, its plain difference still within half a box
  // length on every periodic axis. The comparisons lean towards a rebuild by a relative 1e-9.
  // A rebuild is also called when dmax exceeds the skin or the movers get too many to examine
  // cheaply. The answer depends on the positions alone, not on the thread count.
  bool list_still_exact(const Particles<D>& p, const Box<D>& box, double dmax, const std::vector<std::uint32_t>& all) {
    if (dmax > skin_) return false;
    ExactTest e;
    e.x = p.x.data();
    e.box = &box;
    e.rc2 = cutoff_ * cutoff_ * (1 + e.tol);
    e.r2 = list_.radius * list_.radius * (1 - e.tol);
    e.g = geometry_of(box_, list_.radius * list_.radius);  // as the build had it (same lengths: else a rebuild)
    // the conventional cells within reach of a mover (the cells of a geometry with a basis
    // reach up to a conventional diagonal beyond their own one)
    const Vec<D>& A = tiling_.conventional_cell();
    e.reach = cutoff_ * (1 + e.tol) + dmax + (tiling_.simple() ? 0.0 : std::sqrt(dot<D>(A, A)));
    const int T = p.size() >= 8192 ? threads_ : 1;
    const std::size_t M = all.size();
    bool bad = false;
#pragma omp parallel for schedule(dynamic, 2) reduction(|| : bad) if (T > 1 && M >= 16)
    for (std::size_t q = 0; q < M; ++q)
      if (!bad) bad = !mover_kept(e, all[q]);
    return !bad;
  }
  struct Geometry {
    const Box<D>* box;
    double r2;
    Vec<D> half_L, Lp, invL;  // half the periodic lengths (inf if not periodic); L and 1/L (0 if not)
  };
  static Geometry geometry_of(const Box<D>& box, double r2) {
    Geometry g{&box, r2, {}, {}, {}};
    for (int k = 0; k < D; ++k) {
      g.half_L[k] = box.periodic(k) ? 0.5 * box.length(k) : std::numeric_limits<double>::infinity();
      g.Lp[k] = box.periodic(k) ? box.length(k) : 0.0;
      g.invL[k] = box.periodic(k) ? 1.0 / box.length(k) : 0.0;
    }
    return g;
  }
  struct ExactTest {
    const Vec<D>* x;  // present positions
    const Box<D>* box;
    double tol = 1e-9, rc2 = 0, r2 = 0, reach = 0;
    Geometry g{};  // the build's box: half lengths, L and 1/L
  };
  // The pairs of mover a with the particles within e.reach of its present position, looked up
  // in the build's cells one row along axis 0 at a time (all its basis sites: within a pencil
  // a run of consecutive indices, so its particles are one range of the cell order).
  bool mover_kept(const ExactTest& e, std::uint32_t a) const {
    const Vec<D>& A = tiling_.conventional_cell();
    const Vec<D>& org = tiling_.origin();
    const auto& grid = tiling_.grid();
    const int nb = static_cast<int>(tiling_.basis_count());
    const Vec<D>& xa = e.x[a];
    auto wrap = [&](int u, int k) {
      if (!box_.periodic(k)) return u;
      if (u >= 0 && u < grid[k]) return u;  // (most cells: no division)
      return ((u % grid[k]) + grid[k]) % grid[k];
    };
    // per axis the first (unwrapped) conventional cell within reach, and how many
    std::array<int, D> lo, cnt;
    std::size_t rows = 1;
    for (int k = 0; k < D; ++k) {
      lo[k] = static_cast<int>(std::floor((xa[k] - org[k] - e.reach) / A[k]));
      int hi = static_cast<int>(std::floor((xa[k] - org[k] + e.reach) / A[k]));
      if (box_.periodic(k)) {
        if (hi - lo[k] + 1 >= grid[k]) lo[k] = 0, hi = grid[k] - 1;  // the whole axis, each cell once
      } else {
        lo[k] = std::max(lo[k], 0), hi = std::min(hi, grid[k] - 1);
      }
      cnt[k] = hi - lo[k] + 1;
      if (cnt[k] <= 0) return true;
      if (k > 0) rows *= static_cast<std::size_t>(cnt[k]);
    }
    // the candidates' runs in the cell order, checked a batch at a time
    std::array<Span, 128> spans;
    std::size_t ns = 0;
    auto add = [&](std::uint32_t m0, std::uint32_t m1) {
      if (m0 == m1) return true;
      spans[ns++] = {m0, m1};
      if (ns < spans.size()) return true;
      ns = 0;
      return kept(e, a, spans.data(), spans.size());
    };
    // the rows across axes 1 .. D-1: u counts them like an odometer (unwrapped, axis 1 fastest)
    std::array<int, D> u = lo;
    for (std::size_t o = 0; o < rows; ++o) {
      if (o > 0)
        for (int k = 1; k < D; ++k) {
          if (++u[k] < lo[k] + cnt[k]) break;
          u[k] = lo[k];
        }
      std::array<int, D> cc;
      double gap2 = 0;  // from the mover to the row's box across axes 1 .. D-1 (unwrapped)
      for (int k = 1; k < D; ++k) {
        if (cnt[k] < grid[k] || !box_.periodic(k)) {
          const double b0 = org[k] + u[k] * A[k];
          const double g = std::max({0.0, b0 - xa[k], xa[k] - b0 - A[k]});
          gap2 += g * g;
        }
        cc[k] = wrap(u[k], k);
      }
      if (gap2 > e.reach * e.reach) continue;
      // the row's cells along axis 0 within reach, in pieces that do not wrap
      int u0 = lo[0], u1 = lo[0] + cnt[0] - 1;
      if (cnt[0] < grid[0] || !box_.periodic(0)) {
        const double w = std::sqrt(e.reach * e.reach - gap2);
        u0 = std::max(u0, static_cast<int>(std::floor((xa[0] - org[0] - w) / A[0])));
        u1 = std::min(u1, static_cast<int>(std::floor((xa[0] - org[0] + w) / A[0])));
      }
      for (int s0 = u0; s0 <= u1;) {
        const int w0 = wrap(s0, 0);
        const int len = std::min(u1 - s0 + 1, grid[0] - w0);  // up to the box's face
        s0 += len;
        cc[0] = w0;
        const std::uint32_t c0 = tiling_.index(cc, 0);
        cc[0] = w0 + len - 1;
        const std::uint32_t c1 = tiling_.index(cc, nb - 1);
        if (c1 - c0 + 1 == static_cast<std::uint32_t>(len * nb)) {  // one run
          if (!add(start_[c0], start_[c1 + 1])) return false;
          continue;
        }
        for (int piece = 0; piece < len * nb; ++piece) {  // a row crossing a pencil face: cell by cell
          cc[0] = w0 + piece / nb;
          const std::uint32_t c = tiling_.index(cc, piece % nb);
          if (!add(start_[c], start_[c + 1])) return false;
        }
      }
    }
    return kept(e, a, spans.data(), ns);
  }
  struct Span {
    std::uint32_t m0, m1;  // particles m0 .. m1-1 of the cell order
  };
  // Mover a against the particles of n spans (pairs_kept).
  bool kept(const ExactTest& e, std::uint32_t a, const Span* sp, std::size_t n) const {
#if MODMD_CELLS_AVX512
    if constexpr (D == 3)
      if (cpu_has_avx512()) return pairs_kept_avx512(e, a, sp, n);
#endif
    for (std::size_t q = 0; q < n; ++q)
      if (!pairs_kept(e, a, sp[q].m0, sp[q].m1)) return false;
    return true;
  }
  // Mover a against the particles m0 .. m1-1 of the cell order: false if one of them is within
  // the cutoff now and missing from the list, or listed plain while its plain difference is no
  // longer the nearest image (the comparisons lean towards false by e.tol).
  bool pairs_kept(const ExactTest& e, std::uint32_t a, std::uint32_t m0, std::uint32_t m1) const {
    const std::uint32_t ma = position_[a];
    for (std::uint32_t m = m0; m < m1; ++m) {
      const std::uint32_t j = members_[m];
      Vec<D> dn;
      for (int k = 0; k < D; ++k) dn[k] = e.x[a][k] - e.x[j][k];
      Vec<D> dm = dn;
      e.box->minimum_image(dm);
      if (j == a || dot<D>(dm, dm) >= e.rc2) continue;  // beyond the cutoff now
      Vec<D> db;
      bool plain = true;  // as the build computed it
      for (int k = 0; k < D; ++k) {
        db[k] = xs_[k][ma] - xs_[k][m];
        plain &= std::fabs(db[k]) <= e.g.half_L[k];
      }
      box_.minimum_image(db);
      if (!(dot<D>(db, db) < e.r2)) return false;  // not in the list
      if (plain)
        for (int k = 0; k < D; ++k)
          if (!(std::fabs(dn[k]) < e.g.half_L[k] * (1 - e.tol))) return false;
    }
    return true;
  }

  // The bounding box of n positions (x(i, k): coordinate k of position i) on the open axes of
  // box; infinite bounds on periodic ones, where the tiling does not use them.
  template <class X>
  static void extent(const Box<D>& box, std::size_t n, X x, Vec<D>& lo, Vec<D>& hi) {
    bool all_periodic = true;
    for (int k = 0; k < D; ++k) {
      lo[k] = std::numeric_limits<double>::infinity();
      hi[k] = -lo[k];
      all_periodic &= box.periodic(k);
    }
    if (all_periodic) return;
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) {
        lo[k] = std::min(lo[k], x(i, k));
        hi[k] = std::max(hi[k], x(i, k));
      }
  }

  void build(const Particles<D>& p, const Box<D>& box) override {
    const std::size_t n = p.size();
    const double r = list_.radius, r2 = r * r;
    // The tiling: for non-periodic axes it covers the particles' current extent.
    Vec<D> lo, hi;
    extent(box, n, [&](std::size_t i, int k) { return p.x[i][k]; }, lo, hi);
    tiling_.setup(geometry_, cell_size_, r, box, lo, hi, pencil_particles_, n);
    const std::size_t ncell = tiling_.cells();
    const bool split = n >= 8192;  // the O(N) passes below split over the threads from here on
    // Counting sort of particles into cells (stable: ascending index within a cell).
    resize_large(cell_of_, n);  // large arrays on huge pages (modmd/memory.hpp)
    start_.assign(ncell + 1, 0);
    {
      const Vec<D>* x = p.x.data();
      std::uint32_t* co = cell_of_.data();
#pragma omp parallel for schedule(static) if (split)
      for (std::size_t i = 0; i < n; ++i) co[i] = tiling_.cell_of(x[i]);
    }
    // (start_[c] counts cell c, then holds its end; filling from the last particle down moves
    // it to the cell's start and keeps ascending indices within a cell: no second array)
    for (std::size_t i = 0; i < n; ++i) ++start_[cell_of_[i]];
    for (std::size_t c = 1; c < ncell; ++c) start_[c] += start_[c - 1];
    start_[ncell] = static_cast<std::uint32_t>(n);
    resize_large(members_, n);
    resize_large(position_, n);
    for (std::size_t i = n; i-- > 0;) {
      position_[i] = --start_[cell_of_[i]];
      members_[position_[i]] = static_cast<std::uint32_t>(i);
    }
    // Positions in cell order, one array per axis: the candidate loop streams through memory.
    for (int k = 0; k < D; ++k) resize_large(xs_[k], n);
    {
      const Vec<D>* x = p.x.data();
      const std::uint32_t* mem = members_.data();
      std::array<double*, D> xs;
      for (int k = 0; k < D; ++k) xs[k] = xs_[k].data();
#pragma omp parallel for schedule(static) if (split)
      for (std::size_t m = 0; m < n; ++m)
        for (int k = 0; k < D; ++k) xs[k][m] = x[mem[m]][k];
    }

    // The half list, particle by particle; within a row the partners whose plain difference is
    // the nearest image come first (see PairList). Candidates come in runs of cells that are
    // consecutive in memory; the loop over a run is branch-free (every candidate is written,
    // the fill counters advance only for pairs within the radius).
    // Threads: thread t makes the rows of particles [lo_t, hi_t) into its own region of j
    // (capacity from the last build); the regions are then moved together. A region that
    // overflows (the first build, or a much denser state) grows and the build is repeated.
    resize_large(list_.offset, n + 1);
    resize_large(list_.image, n);
    const int T = n >= 4096 ? threads_ : 1;
    if (caps_.size() != static_cast<std::size_t>(T)) caps_.assign(static_cast<std::size_t>(T), 0);
    used_.assign(static_cast<std::size_t>(T), 0);
    need_.assign(static_cast<std::size_t>(T), 0);
    examined_.assign(static_cast<std::size_t>(T), 0);
    wrapped_.resize(static_cast<std::size_t>(T));
    rowbuf_.resize(static_cast<std::size_t>(T));
    words_.resize(static_cast<std::size_t>(T));
    runs_.resize(static_cast<std::size_t>(T));
    base_.resize(static_cast<std::size_t>(T) + 1);
    const Geometry g = geometry_of(box, r2);
    counts_.assign(static_cast<std::size_t>(T), 0);
    const bool simd = D == 3 && cpu_has_avx512();
    const bool compact = want_compact(n);
    // The pencils of the last sort hold for the particle order it made (until indices change)
    if (!pencil_start_.empty() && (pencil_gen_ != p.generation() || pencil_start_.back() != n)) pencil_start_.clear();
    spare_.resize(static_cast<std::size_t>(T));
    if (compact != list_.compact || !built_) {  // the form changed (or the first build): fresh capacities
      std::vector<std::uint32_t>().swap(list_.j);
      std::vector<std::uint16_t>().swap(list_.code);
      std::fill(caps_.begin(), caps_.end(), std::size_t{0});
      list_.compact = compact;
    }
    if (caps_[0] == 0) {  // first build: the expected number of partners (uniform density) plus a margin
      double volume = 1;
      for (int k = 0; k < D; ++k) volume *= box.periodic(k) ? box.length(k) : std::max(hi[k] - lo[k], r);
      const double ball = D == 3 ? 4.0 / 3.0 * M_PI * r * r * r : M_PI * r * r;
      const double per_row = 0.5 * ball * static_cast<double>(n) / volume;
      // (7 % over: the count of a liquid or a lattice is within a few per cent of it; a shortfall
      // costs one more build, a surplus stays allocated: peak memory)
      // (compact form: words, about one per pair and a few escapes per row)
      const double words = compact ? 1.07 * per_row + 2.0 : 1.07 * per_row;
      for (int t = 0; t < T; ++t) caps_[t] = static_cast<std::size_t>(words * static_cast<double>(n) / T) + 8192;
    }
    // (rows of about equal work: particles, in ranges that follow the threads' speeds in the
    // last builds, whatever `[run] balance` says: the list is the same for any split)
    split_.split_even(n, T, bounds_);
    for (int attempt = 0;; ++attempt) {
      base_[0] = 0;
      for (int t = 0; t < T; ++t) base_[t + 1] = base_[t] + caps_[t];
      if (compact) grow(list_.code, base_[T] + 8);
      else grow(list_.j, base_[T]);
      bool over = false;
#pragma omp parallel num_threads(T) if (T > 1) reduction(|| : over)
      {
        const int t = T > 1 ? thread_index() : 0;
        const std::size_t i0 = bounds_[static_cast<std::size_t>(t)], i1 = bounds_[static_cast<std::size_t>(t) + 1];
        split_.begin(t);
        if (compact) over = simd ? !rows<true, true>(g, i0, i1, t) : !rows<false, true>(g, i0, i1, t);
        else over = simd ? !rows<true, false>(g, i0, i1, t) : !rows<false, false>(g, i0, i1, t);
        split_.end(t);
      }
      if (!over) break;
      for (int t = 0; t < T; ++t) caps_[t] = std::max(caps_[t], need_[t]);
    }
    // Move the regions together and shift their rows' offsets.
    std::size_t np = used_[0];
    for (int t = 1; t < T; ++t) {
      if (compact) std::memmove(list_.code.data() + np, list_.code.data() + base_[t], used_[t] * sizeof(std::uint16_t));
      else std::memmove(list_.j.data() + np, list_.j.data() + base_[t], used_[t] * sizeof(std::uint32_t));
      const std::uint32_t shift = static_cast<std::uint32_t>(base_[t] - np);
      for (std::size_t i = bounds_[static_cast<std::size_t>(t)]; i < bounds_[static_cast<std::size_t>(t) + 1]; ++i) {
        list_.offset[i] -= shift;
        list_.image[i] -= shift;
      }
      np += used_[t];
    }
    split_.update_even(bounds_);
    std::uint64_t examined = 0;
    std::size_t total_cap = 0;
    list_.count = 0;
    for (int t = 0; t < T; ++t) {
      examined += examined_[t];
      list_.count += counts_[t];
      // Room to grow before the next build (else: one more try). A region keeps its size while
      // the build left it at least 1/32 spare and it is at most twice what the build needs:
      // regions that followed every rise of a liquid's pair count outgrew the block at about
      // every other build, and each new block costs its page faults and zeroing, serially on
      // the main thread (in.lj: 4 of the 8 fresh 5-MB blocks of 500 steps).
      const std::size_t want = used_[t] + used_[t] / 16 + 4096;
      if (used_[t] + used_[t] / 32 + 2048 > caps_[t] || 2 * want < caps_[t]) caps_[t] = want;
      total_cap += caps_[t];
    }
    if (compact) {
      list_.code.resize(np + 8);  // 8 spare zero words: a kernel may load a whole chunk at a row's end
      std::fill(list_.code.end() - 8, list_.code.end(), std::uint16_t{0});
      if (list_.code.capacity() > 2 * total_cap) list_.code.shrink_to_fit();  // after an overestimate or a dilution
    } else {
      list_.j.resize(np);
      if (list_.j.capacity() > 2 * total_cap) list_.j.shrink_to_fit();
    }
    list_.offset[n] = static_cast<std::uint32_t>(np);
    list_.candidates = examined;
    list_.cells = tiling_.cells();
    if (stencil_cells_ != tiling_.cells()) {  // O(cells): only when the tiling changed
      mean_stencil_ = tiling_.mean_half_stencil();
      stencil_cells_ = tiling_.cells();
    }
    list_.stencil = mean_stencil_;
    ++list_.builds;
    generation_ = p.generation();
    box_ = box;
    built_ = true;
  }

  const PairList& pairs() const override { return list_; }


  // Rows [lo, hi) into thread t's region. false: the region is too small (need_[t] says how
  // large it should be).
  // Compact: the row is made in a buffer, encoded into 16-bit words (PairList), then copied
  // into the region. (Its order stays the candidate order: sorting the partners makes
  // neighbouring lanes of the force kernel write overlapping 32-byte windows, which defeats
  // store forwarding: in.lj 3.0 -> 4.4 s.)
  template <bool Simd, bool Compact>
  bool rows(const Geometry& g, std::size_t lo, std::size_t hi, int t) {
    std::uint32_t* const region = Compact ? nullptr : list_.j.data() + base_[t];
    std::uint16_t* const wregion = Compact ? list_.code.data() + base_[t] : nullptr;
    const std::size_t cap = caps_[t];
    auto& wrapped = wrapped_[t];
    auto& rowbuf = rowbuf_[t];
    auto& words = words_[t];
    std::size_t count = 0;
    std::size_t used = 0;
    std::uint64_t examined = 0;
    auto& runs = runs_[t];
    if (runs.size() < tiling_.max_runs()) runs.resize(tiling_.max_runs());
    std::uint32_t run_cell = std::numeric_limits<std::uint32_t>::max();
    std::size_t nruns = 0;
    const cells::Run* rb = nullptr;
    auto& spare = spare_[t];
    const bool group = !pencil_start_.empty();
    std::size_t pencil = 0;  // the own pencil of row i (rows come in ascending order)
    if (group)
      pencil = static_cast<std::size_t>(std::upper_bound(pencil_start_.begin(), pencil_start_.end(),
                                                         static_cast<std::uint32_t>(lo)) -
                                        pencil_start_.begin()) -
               1;
    for (std::size_t i = lo; i < hi; ++i) {
      const std::uint32_t c = cell_of_[i];
      const std::uint32_t own = position_[i];
      std::size_t candidates = 0;
      if (c != run_cell) {  // the stencil's runs for this cell (consecutive rows often share it)
        rb = tiling_.stencil(c, runs.data(), nruns);
        run_cell = c;
      }
      const cells::Run* re = rb + nruns;
      for (const cells::Run* run = rb; run != re; ++run) candidates += start_[run->last + 1] - start_[run->first];
      // estimate what the region needs: the rows so far, extrapolated
      auto short_of_room = [&](std::size_t row) {
        const double per_row = i > lo ? static_cast<double>(used) / static_cast<double>(i - lo) : static_cast<double>(row);
        need_[t] = std::max(cap + cap / 16, static_cast<std::size_t>(per_row * static_cast<double>(hi - lo) * 1.07) +
                                                3 * row + 4096);
        return false;
      };
      if (!Compact && used + candidates + 16 > cap) return short_of_room(candidates);
      if (wrapped.size() < candidates + 16) wrapped.resize(2 * (candidates + 16));
      if (Compact && rowbuf.size() < candidates + 16) rowbuf.resize(2 * (candidates + 16));
      if (group && spare.size() < candidates + 16) spare.resize(2 * (candidates + 16));
      std::uint32_t* out = Compact ? rowbuf.data() : region + used;
      std::uint32_t* wout = wrapped.data();
      const std::size_t begin = base_[t] + used;
      list_.offset[i] = static_cast<std::uint32_t>(begin);
      std::size_t a = 0, w = 0;
      for (const cells::Run* run = rb; run != re; ++run) {
        // the run that starts with the own cell begins after i (pairs i < j within a cell)
        const std::uint32_t m0 = run->first == c ? own + 1 : start_[run->first];
        const std::uint32_t m1 = start_[run->last + 1];
        if constexpr (Simd && D == 3) {
          candidates_avx512(g, i, m0, m1, out, wout, a, w);
        } else {
          for (std::uint32_t m = m0; m < m1; ++m) {
            Vec<D> d;
            bool plain = true;
            for (int k = 0; k < D; ++k) {
              d[k] = xs_[k][own] - xs_[k][m];
              plain &= std::fabs(d[k]) <= g.half_L[k];
            }
            g.box->minimum_image(d);
            const bool in = dot<D>(d, d) < g.r2;
            const std::uint32_t j = members_[m];
            out[a] = j;
            wout[w] = j;
            a += in & plain;
            w += in & !plain;
          }
        }
      }
      examined += candidates - (own + 1 - start_[c]);
      std::copy(wout, wout + w, out + a);
      if (group) {  // each part's partners by pencil, the own pencil first
        while (i >= pencil_start_[pencil + 1]) ++pencil;
        group_by_pencil(out, a, pencil, spare.data());
        group_by_pencil(out + a, w, pencil, spare.data());
      }
      if constexpr (Compact) {
        // straight into the region when even all-escape words fit, else through the buffer
        const bool room = used + 3 * (a + w) + 8 <= cap;
        if (!room && words.size() < 3 * (a + w) + 8) words.resize(2 * (3 * (a + w) + 8));
        std::uint16_t* dst = room ? wregion + used : words.data();
        const std::size_t wa = encode<Simd>(out, a, i, dst);
        const std::size_t ww = encode<Simd>(out + a, w, i, dst + wa);
        if (!room) {
          if (used + wa + ww > cap) return short_of_room(wa + ww);
          std::copy(words.data(), words.data() + wa + ww, wregion + used);
        }
        list_.image[i] = static_cast<std::uint32_t>(begin + wa);
        used += wa + ww;
      } else {
        list_.image[i] = static_cast<std::uint32_t>(begin + a);
        used += a + w;
      }
      count += a + w;
    }
    used_[t] = used;
    examined_[t] = examined;
    counts_[t] = count;
    return true;
  }

  // Orders a row's partners p[0..n) by pencil (pencil_start_), stably: those of pencil P (the
  // row's own) first, then those of the pencil of the first one left, and so on. In the
  // stencil's order a row near a pencil face alternates between its own and the neighbouring
  // pencils, far apart in memory: each switch is an escape in the compact form (6 bytes).
  // Grouped, a row pays one escape per neighbouring pencil. Both list forms get the same order.
  void group_by_pencil(std::uint32_t* p, std::size_t n, std::size_t P, std::uint32_t* spare) const {
    std::uint32_t lo = pencil_start_[P], width = pencil_start_[P + 1] - lo;
    bool own = true;  // (most rows: every partner in the own pencil; a read-only, vectorised check)
    for (std::size_t q = 0; q < n; ++q) own &= p[q] - lo < width;
    if (own) return;
    for (std::size_t s = 0; n - s > 1;) {
      std::size_t k = s, r = 0;
      for (std::size_t q = s; q < n; ++q) {  // (k <= q: in place)
        const std::uint32_t j = p[q];
        const bool in = j - lo < width;
        p[k] = j;
        spare[r] = j;
        k += in;
        r += !in;
      }
      if (r == 0) return;
      std::copy(spare, spare + r, p + k);
      s = k;
      const auto next = std::upper_bound(pencil_start_.begin(), pencil_start_.end(), p[s]);
      lo = *(next - 1);
      width = *next - lo;
    }
  }

  // The compact form of partners p[0..n) of one part of row i (PairList::encode, with a vector
  // fast path): returns the words written (w has room for 3 n + 8: the vector path stores whole
  // chunks).
  template <bool Simd>
  static std::size_t encode(const std::uint32_t* p, std::size_t n, std::size_t i, std::uint16_t* w) {
    std::uint32_t base = PairList::start(i);
    if constexpr (Simd && D == 3) return encode_avx512(p, n, base, w);
    return PairList::encode(p, n, base, w);
  }
#if MODMD_CELLS_AVX512
  // 8 partners at a time: the words before the first partner out of the base's reach are
  // stored as a vector, that partner goes through PairList::encode (an escape, which moves the
  // base), and the next chunk starts after it.
  __attribute__((target("avx512f,avx512dq,avx512vl"))) static std::size_t encode_avx512(const std::uint32_t* p,
                                                                                        std::size_t n,
                                                                                        std::uint32_t& base,
                                                                                        std::uint16_t* w) {
    const __m256i lo = _mm256_set1_epi32(-32767), hi = _mm256_set1_epi32(32767);
    std::size_t k = 0;
    for (std::size_t q = 0; q < n;) {
      const std::size_t cnt = n - q < 8 ? n - q : 8;
      const __mmask8 live = static_cast<__mmask8>((1u << cnt) - 1u);
      const __m256i j = _mm256_maskz_loadu_epi32(live, p + q);
      const __m256i d = _mm256_sub_epi32(j, _mm256_set1_epi32(static_cast<int>(base)));  // modulo 2^32, like the decoding
      const __mmask8 fits = _mm256_mask_cmpge_epi32_mask(live, d, lo) & _mm256_mask_cmple_epi32_mask(live, d, hi);
      const unsigned out = static_cast<unsigned>(live & ~fits);
      const std::size_t take = out ? static_cast<std::size_t>(__builtin_ctz(out)) : cnt;
      _mm256_mask_cvtepi32_storeu_epi16(w + k, static_cast<__mmask8>((1u << take) - 1u), d);
      k += take;
      q += take;
      if (out) k += PairList::encode(p + q++, 1, base, w + k);  // the escape
    }
    return k;
  }
#else
  static std::size_t encode_avx512(const std::uint32_t* p, std::size_t n, std::uint32_t& base, std::uint16_t* w) {
    return PairList::encode(p, n, base, w);
  }
#endif
  // Makes v at least `size` long without geometric growth. Within its capacity (the last
  // build's regions plus their room to grow) the block is kept: a fresh one would cost page
  // faults and zeroing at every build (10^7 atoms: 850 MB each time). Beyond it the old
  // contents are not kept (the build overwrites them), so the old block is freed before the new
  // one is touched.
  template <class T>
  static void grow(std::vector<T>& v, std::size_t size) {
    if (v.size() >= size) return;
    if (v.capacity() >= size) {
      v.resize(size);
      return;
    }
    std::vector<T>().swap(v);
    resize_large(v, size);  // (empty: exactly `size`, no geometric growth)
  }

#if MODMD_CELLS_AVX512
  // d minus its nearest multiple of L (iL = 1/L; L = iL = 0 on open axes)
  __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) static inline __m512d image(__m512d d, __m512d L,
                                                                                                 __m512d iL) {
    constexpr int rnd = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
    return _mm512_sub_pd(d, _mm512_mul_pd(L, _mm512_roundscale_pd(_mm512_mul_pd(d, iL), rnd)));
  }
  // dx^2 + dy^2 + dz^2 (no fused multiply-add: the same sums as the portable loops)
  __attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) static inline __m512d norm2(__m512d dx, __m512d dy,
                                                                                                 __m512d dz) {
    return _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
  }
  // Candidates m0..m1-1 of particle i, 8 at a time: distances in SIMD, the partners within the
  // radius compressed into out (plain) and wout (across a periodic face) in candidate order,
  // exactly as the portable loop (same arithmetic, no fused multiply-add).
  __attribute__((target("avx512f,avx512dq,avx512vl"))) void candidates_avx512(const Geometry& g, std::size_t i,
                                                                              std::uint32_t m0, std::uint32_t m1,
                                                                              std::uint32_t* out, std::uint32_t* wout,
                                                                              std::size_t& a, std::size_t& w) const {
    const double* X = xs_[0].data();
    const double* Y = xs_[1].data();
    const double* Z = xs_[2].data();
    const std::uint32_t own = position_[i];
    const __m512d xi = _mm512_set1_pd(X[own]), yi = _mm512_set1_pd(Y[own]), zi = _mm512_set1_pd(Z[own]);
    const __m512d hx = _mm512_set1_pd(g.half_L[0]), hy = _mm512_set1_pd(g.half_L[1]), hz = _mm512_set1_pd(g.half_L[2]);
    const __m512d Lx = _mm512_set1_pd(g.Lp[0]), Ly = _mm512_set1_pd(g.Lp[1]), Lz = _mm512_set1_pd(g.Lp[2]);
    const __m512d ix = _mm512_set1_pd(g.invL[0]), iy = _mm512_set1_pd(g.invL[1]), iz = _mm512_set1_pd(g.invL[2]);
    const __m512d r2max = _mm512_set1_pd(g.r2);
    for (std::uint32_t m = m0; m < m1; m += 8) {
      const std::uint32_t rem = m1 - m;
      const __mmask8 k = rem >= 8 ? __mmask8(0xFF) : __mmask8((1u << rem) - 1u);
      __m512d dx = _mm512_sub_pd(xi, _mm512_maskz_loadu_pd(k, X + m));
      __m512d dy = _mm512_sub_pd(yi, _mm512_maskz_loadu_pd(k, Y + m));
      __m512d dz = _mm512_sub_pd(zi, _mm512_maskz_loadu_pd(k, Z + m));
      const __mmask8 plain = _mm512_cmp_pd_mask(_mm512_abs_pd(dx), hx, _CMP_LE_OQ) &
                             _mm512_cmp_pd_mask(_mm512_abs_pd(dy), hy, _CMP_LE_OQ) &
                             _mm512_cmp_pd_mask(_mm512_abs_pd(dz), hz, _CMP_LE_OQ);
      dx = image(dx, Lx, ix), dy = image(dy, Ly, iy), dz = image(dz, Lz, iz);
      const __m512d r2 = norm2(dx, dy, dz);
      const __mmask8 in = _mm512_mask_cmp_pd_mask(k, r2, r2max, _CMP_LT_OQ);
      const __m256i j = _mm256_maskz_loadu_epi32(k, members_.data() + m);
      // compress in registers, then plain stores (8 lanes; the buffers have room for them)
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + a), _mm256_maskz_compress_epi32(static_cast<__mmask8>(in & plain), j));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(wout + w), _mm256_maskz_compress_epi32(static_cast<__mmask8>(in & ~plain), j));
      a += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(in & plain)));
      w += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(in & ~plain & 0xFF)));
    }
  }
  // pairs_kept, 8 candidates at a time (3D): the present positions gathered through members_,
  // the build's from its cell-ordered copy. Minimum images by rounding to nearest (the portable
  // loop: a truncation of d/L + 8.5; they differ only at exact half-box ties, far inside the
  // test's margin of e.tol). Profile, 1372 atoms: the scalar test was 10 % of the run.
  __attribute__((target("avx512f,avx512dq,avx512vl"))) bool pairs_kept_avx512(const ExactTest& e, std::uint32_t a,
                                                                              const Span* sp, std::size_t n) const {
    const std::uint32_t ma = position_[a];
    const double* X = &e.x[0][0];
    const double *bx = xs_[0].data(), *by = xs_[1].data(), *bz = xs_[2].data();
    const __m512d xa = _mm512_set1_pd(e.x[a][0]), ya = _mm512_set1_pd(e.x[a][1]), za = _mm512_set1_pd(e.x[a][2]);
    const __m512d xb = _mm512_set1_pd(bx[ma]), yb = _mm512_set1_pd(by[ma]), zb = _mm512_set1_pd(bz[ma]);
    const __m512d Lx = _mm512_set1_pd(e.g.Lp[0]), Ly = _mm512_set1_pd(e.g.Lp[1]), Lz = _mm512_set1_pd(e.g.Lp[2]);
    const __m512d ix = _mm512_set1_pd(e.g.invL[0]), iy = _mm512_set1_pd(e.g.invL[1]), iz = _mm512_set1_pd(e.g.invL[2]);
    const __m512d hx = _mm512_set1_pd(e.g.half_L[0]), hy = _mm512_set1_pd(e.g.half_L[1]), hz = _mm512_set1_pd(e.g.half_L[2]);
    const double shrink = 1 - e.tol;
    const __m512d sx = _mm512_set1_pd(e.g.half_L[0] * shrink), sy = _mm512_set1_pd(e.g.half_L[1] * shrink),
                  sz = _mm512_set1_pd(e.g.half_L[2] * shrink);
    const __m512d rc2 = _mm512_set1_pd(e.rc2), r2 = _mm512_set1_pd(e.r2);
    const __m256i self = _mm256_set1_epi32(static_cast<int>(a));
    for (std::size_t q = 0; q < n; ++q) {
      for (std::uint32_t m = sp[q].m0, m1 = sp[q].m1; m < m1; m += 8) {
        const std::uint32_t rem = m1 - m;
        const __mmask8 k = rem >= 8 ? __mmask8(0xFF) : __mmask8((1u << rem) - 1u);
        const __m256i j = _mm256_maskz_loadu_epi32(k, members_.data() + m);
        const __m256i j3 = _mm256_add_epi32(_mm256_slli_epi32(j, 1), j);
        const __m512d zero = _mm512_setzero_pd();
        const __m512d dnx = _mm512_sub_pd(xa, _mm512_mask_i32gather_pd(zero, k, j3, X, 8));
        const __m512d dny = _mm512_sub_pd(ya, _mm512_mask_i32gather_pd(zero, k, j3, X + 1, 8));
        const __m512d dnz = _mm512_sub_pd(za, _mm512_mask_i32gather_pd(zero, k, j3, X + 2, 8));
        const __m512d dx = image(dnx, Lx, ix), dy = image(dny, Ly, iy), dz = image(dnz, Lz, iz);
        const __m512d d2 = norm2(dx, dy, dz);
        // (not >= rc2, as in pairs_kept: a NaN distance counts as near)
        const __mmask8 near = _mm512_mask_cmp_pd_mask(k & ~_mm256_cmpeq_epi32_mask(j, self), d2, rc2, _CMP_NGE_UQ);
        if (!near) continue;  // (most runs: nobody within the cutoff now)
        const __m512d bdx = _mm512_sub_pd(xb, _mm512_maskz_loadu_pd(k, bx + m));
        const __m512d bdy = _mm512_sub_pd(yb, _mm512_maskz_loadu_pd(k, by + m));
        const __m512d bdz = _mm512_sub_pd(zb, _mm512_maskz_loadu_pd(k, bz + m));
        const __mmask8 plain = _mm512_cmp_pd_mask(_mm512_abs_pd(bdx), hx, _CMP_LE_OQ) &
                               _mm512_cmp_pd_mask(_mm512_abs_pd(bdy), hy, _CMP_LE_OQ) &
                               _mm512_cmp_pd_mask(_mm512_abs_pd(bdz), hz, _CMP_LE_OQ);
        const __m512d ex = image(bdx, Lx, ix), ey = image(bdy, Ly, iy), ez = image(bdz, Lz, iz);
        const __m512d b2 = norm2(ex, ey, ez);
        if (_mm512_mask_cmp_pd_mask(near, b2, r2, _CMP_NLT_UQ)) return false;  // not in the list
        // listed plain: the plain difference must still be the nearest image
        const __mmask8 still = _mm512_cmp_pd_mask(_mm512_abs_pd(dnx), sx, _CMP_LT_OQ) &
                               _mm512_cmp_pd_mask(_mm512_abs_pd(dny), sy, _CMP_LT_OQ) &
                               _mm512_cmp_pd_mask(_mm512_abs_pd(dnz), sz, _CMP_LT_OQ);
        if (near & plain & ~still) return false;
      }
    }
    return true;
  }
#else
  void candidates_avx512(const Geometry&, std::size_t, std::uint32_t, std::uint32_t, std::uint32_t*, std::uint32_t*,
                         std::size_t&, std::size_t&) const {}
#endif

  // A compact list of checkpoints written before the form of PairList changed (each word a
  // difference from the previous partner, "previous" starting at i in each part), as the plain
  // form: the same pairs in the same order (the next build chooses the form anew).
  void plain_from_differences(const std::vector<std::uint64_t>& words, std::size_t count) {
    const std::vector<std::uint16_t> w(words.begin(), words.end());  // (escapes as in PairList)
    const std::size_t n = list_.image.size();
    if (list_.offset.size() != n + 1 || list_.offset[n] > w.size())
      throw std::runtime_error("cell-list: malformed compact list");
    for (std::size_t i = 0; i < n; ++i)  // (each row's two parts within the words, in order)
      if (list_.offset[i] > list_.image[i] || list_.image[i] > list_.offset[i + 1])
        throw std::runtime_error("cell-list: malformed compact list");
    std::vector<std::uint32_t> offset(n + 1), image(n), j;
    j.reserve(count);
    for (std::size_t i = 0; i < n; ++i) {
      offset[i] = static_cast<std::uint32_t>(j.size());
      for (int part = 0; part < 2; ++part) {
        if (part == 1) image[i] = static_cast<std::uint32_t>(j.size());
        std::uint32_t prev = static_cast<std::uint32_t>(i);
        const std::uint64_t q1 = part ? list_.offset[i + 1] : list_.image[i];
        for (std::uint64_t q = part ? list_.image[i] : list_.offset[i]; q < q1;) {
          if (w[q] == PairList::escape) {
            if (q + 2 >= q1) throw std::runtime_error("cell-list: malformed compact list");
            prev = PairList::escaped(w.data(), static_cast<std::uint32_t>(q));
            q += 3;
          } else {
            prev += static_cast<std::uint32_t>(static_cast<std::int32_t>(static_cast<std::int16_t>(w[q])));
            ++q;
          }
          if (prev >= n) throw std::runtime_error("cell-list: malformed compact list");
          j.push_back(prev);
        }
      }
    }
    offset[n] = static_cast<std::uint32_t>(j.size());
    if (j.size() != count) throw std::runtime_error("cell-list: malformed compact list");
    list_.offset = std::move(offset);
    list_.image = std::move(image);
    list_.j = std::move(j);
    list_.compact = false;
    list_.count = list_.j.size();
    std::vector<std::uint16_t>().swap(list_.code);
  }

  // Checkpoints: the list itself and the positions it was built at, so that a continued run
  // uses the very same pairs in the same order (bit-identical forces).
  void save_state(StateArchive& a) const override {
    a.put("offset", widen(list_.offset));
    a.put("image", widen(list_.image));
    a.put("j", widen(list_.j));
    a.put("code", std::vector<std::uint64_t>(list_.code.begin(), list_.code.end()));
    a.put_count("code_form", 2);  // offsets from a base (PairList); 1 (no entry): differences
    a.put("members", widen(members_));
    a.put("counters", std::vector<std::uint64_t>{list_.builds, list_.candidates, list_.cells, sorted_at_, generation_,
                                                 built_ ? 1u : 0u, list_.compact ? 1u : 0u, list_.count});
    a.put("stencil", std::vector<double>{list_.stencil});
    std::vector<double> x0(position_.size() * D), L(D);  // positions at the last build, by particle
    for (std::size_t i = 0; i < position_.size(); ++i)
      for (int k = 0; k < D; ++k) x0[i * D + k] = xs_[k][position_[i]];
    for (int k = 0; k < D; ++k) L[k] = box_.length(k);
    a.put("x0", std::move(x0));
    a.put("box_lengths", std::move(L));
    std::vector<std::uint64_t> per(D);  // (with the lengths and x0: the last build's cells again)
    for (int k = 0; k < D; ++k) per[k] = box_.periodic(k) ? 1 : 0;
    a.put("periodic", std::move(per));
    // the pencils the next build groups rows by (if they still hold for the list's particles)
    a.put("pencils", pencil_gen_ == generation_ ? widen(pencil_start_) : std::vector<std::uint64_t>{});
  }
  void load_state(const StateArchive& a) override {
    list_.offset = narrow(a.u64("offset"));
    list_.image = narrow(a.u64("image"));
    list_.j = narrow(a.u64("j"));
    members_ = narrow(a.u64("members"));
    const auto& c = a.u64("counters");
    if (c.size() != 6 && c.size() != 8) throw std::runtime_error("cell-list: malformed counters");
    // the list in the form it was saved in (the pair layer reads both); the next build chooses
    // the form anew
    const bool compact = c.size() == 8 && c[6] != 0;
    list_.compact = compact;
    if (compact && !a.has("code_form")) {  // differences from the previous partner (the older form)
      plain_from_differences(a.u64("code"), static_cast<std::size_t>(c[7]));
    } else if (compact) {
      if (a.count("code_form") != 2)
        throw std::runtime_error("cell-list: the checkpoint's compact list has form " +
                                 std::to_string(a.count("code_form")) + "; this version reads forms 1 and 2");
      const auto& w = a.u64("code");
      list_.code.assign(w.begin(), w.end());
      list_.count = static_cast<std::size_t>(c[7]);
    } else {
      list_.count = list_.j.size();
    }
    list_.builds = c[0];
    list_.candidates = c[1];
    list_.cells = static_cast<std::size_t>(c[2]);
    sorted_at_ = c[3];
    generation_ = c[4];
    built_ = c[5] != 0;
    list_.stencil = a.number("stencil");
    const auto& x0 = a.doubles("x0");
    const auto& L = a.doubles("box_lengths");
    if (x0.size() % D != 0 || L.size() != D) throw std::runtime_error("cell-list: malformed reference positions");
    const std::size_t n = x0.size() / D;
    if (members_.size() != n) throw std::runtime_error("cell-list: reference positions and cell members differ in count");
    position_.assign(n, 0);
    for (std::size_t m = 0; m < n; ++m) {
      if (members_[m] >= n) throw std::runtime_error("cell-list: malformed cell members");
      position_[members_[m]] = static_cast<std::uint32_t>(m);
    }
    for (int k = 0; k < D; ++k) {
      xs_[k].resize(n);
      for (std::size_t m = 0; m < n; ++m) xs_[k][m] = x0[members_[m] * D + k];
    }
    Vec<D> lengths;
    for (int k = 0; k < D; ++k) lengths[k] = L[k];
    box_.set(lengths, box_.periodic());  // (the periodic flags with the cells, if recorded)
    restore_cells(a);
    pencil_start_.clear();
    if (a.has("pencils")) {
      pencil_start_ = narrow(a.u64("pencils"));
      const bool ok = pencil_start_.empty() ||
                      (pencil_start_.size() > 2 && pencil_start_.front() == 0 && pencil_start_.back() == n &&
                       std::is_sorted(pencil_start_.begin(), pencil_start_.end()));
      if (!ok) throw std::runtime_error("cell-list: malformed pencils");
      pencil_gen_ = generation_;
    }
  }
  // The last build's tiling and cell starts from its box and positions (x0), so that a sort
  // after a restart is the uninterrupted run's (bit-identical continuation). Checkpoints
  // without "periodic" (written by older builds): no sort until the next build.
  void restore_cells(const StateArchive& a) {
    start_.clear();
    const std::size_t n = members_.size();
    if (!a.has("periodic") || !built_ || n == 0 || !(list_.radius > 0)) return;
    const auto& per = a.u64("periodic");
    if (per.size() != D) throw std::runtime_error("cell-list: malformed periodic flags");
    std::array<bool, D> pf;
    for (int k = 0; k < D; ++k) pf[k] = per[k] != 0;
    box_.set(box_.lengths(), pf);
    Vec<D> lo, hi;
    extent(box_, n, [&](std::size_t m, int k) { return xs_[k][m]; }, lo, hi);
    tiling_.setup(geometry_, cell_size_, list_.radius, box_, lo, hi, pencil_particles_, n);
    const std::size_t ncell = tiling_.cells();
    std::vector<std::uint32_t> st(ncell + 1, 0);
    std::uint32_t prev = 0;
    for (std::size_t m = 0; m < n; ++m) {
      Vec<D> x;
      for (int k = 0; k < D; ++k) x[k] = xs_[k][m];
      const std::uint32_t c = tiling_.cell_of(x);
      if (c < prev) return;  // not in cell order: not this tiling's (no sort until the next build)
      prev = c;
      ++st[c + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) st[c + 1] += st[c];
    start_.swap(st);
  }

  // Re-sorting into the cells' order every `sort_every` builds (the first time at the first
  // rebuild), from the last build's cells. The cells are numbered pencil by pencil (Tiling):
  // in the plain grid order (axis 0 fastest) a partner in the next cell layers is touched again
  // a whole layer of the box later, beyond the cache at 10^7 atoms; within a pencil a layer is
  // a pencil's cross-section. The builder's cell-ordered copies then follow the particles'
  // order: the list build and the rebuild check stream through memory (docs/performance.md).
  bool sort_due() const override {
    // the first time from the first build on (an initial state in any order is then in pencil
    // order from the first rebuild), then every sort_every builds; sort_order decides the step
    const std::uint64_t due = sorted_at_ == 0 ? 1 : static_cast<std::uint64_t>(sort_every_);
    return sort_every_ > 0 && built_ && list_.builds - sorted_at_ >= due && members_.size() == position_.size();
  }
  void sort_order(const Particles<D>& p, std::vector<std::uint32_t>& order) override {
    order.clear();
    // Only shortly before the list needs rebuilding anyway: the reorder forces a build, which
    // then replaces the one that was due. The half-skin rebuild comes when some particle has
    // moved skin/2 (checked after the drift of a step, this check is before it): the sort waits
    // until some particle has moved 3/4 of that, a step or two before the rebuild on a liquid's
    // schedule (the exact test rebuilds a few steps later: then the sort's build comes a few
    // steps early, once in sort_every builds). Until then nothing is sorted.
    // (the cells of the last build must be at hand: not so after a restart, until its first build)
    const std::size_t ncell = tiling_.cells();
    if (members_.size() != p.size() || p.generation() != generation_ || ncell == 0 || start_.size() != ncell + 1 ||
        start_[ncell] != p.size())
      return;
    if (!moved_too_far(p, box_, 0.375 * skin_)) return;
    // The cells are numbered in pencil order (Tiling): the members in cell order are the order.
    order.assign(members_.begin(), members_.end());
    std::vector<std::uint32_t> bounds(tiling_.pencils() + 1);
    for (std::size_t P = 0; P <= tiling_.pencils(); ++P) bounds[P] = start_[tiling_.pencil_first(P)];
    sorted_at_ = list_.builds + 1;
    // the builds group rows by these pencils while the order is this one (the reorder that
    // follows changes the generation once)
    pencil_start_.clear();
    if (bounds.size() > 2) pencil_start_.swap(bounds);
    pencil_gen_ = p.generation() + 1;
    // The list is stale after the reorder: its memory goes before the particle arrays are
    // permuted (each through a temporary as large as itself), so a sort does not raise the
    // peak. The next build allocates it again at the capacity it had. A block of at most
    // keep_through_sort bytes stays (its contents are dropped): there the fixed costs make
    // the peak, and a fresh block costs page faults and zeroing on the main thread at the next
    // build (in.lj: the other 4 of the 8 fresh 5-MB blocks of 500 steps).
    if (list_.j.capacity() * sizeof(std::uint32_t) + list_.code.capacity() * sizeof(std::uint16_t) <= keep_through_sort) {
      list_.j.clear();
      list_.code.clear();
    } else {
      std::vector<std::uint32_t>().swap(list_.j);
      std::vector<std::uint16_t>().swap(list_.code);
    }
    list_.offset.clear();
    list_.image.clear();
    list_.count = 0;
  }

 private:
  static std::vector<std::uint64_t> widen(const std::vector<std::uint32_t>& v) { return {v.begin(), v.end()}; }
  static std::vector<std::uint32_t> narrow(const std::vector<std::uint64_t>& v) {
    std::vector<std::uint32_t> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<std::uint32_t>(v[i]);
    return out;
  }
  double skin_, cell_size_;
  bool cells_mode_;
  std::string compact_mode_;
  int threads_ = 1;
  std::int64_t sort_every_ = 0;
  bool exact_rebuild_ = true;
  double cutoff_ = 0;  // the largest pair cutoff (setup)
  std::vector<std::vector<std::uint32_t>> movers_;  // per thread (list_still_exact)
  double pencil_particles_ = 65536;
  std::uint64_t sorted_at_ = 0;
  // first index of each pencil in the particle order of the last sort, and the end (empty: one
  // pencil, or the order has changed since); valid while the particles' generation is pencil_gen_
  std::vector<std::uint32_t> pencil_start_;
  std::uint64_t pencil_gen_ = 0;
  std::vector<std::vector<std::uint32_t>> spare_;  // per thread: the partners of other pencils
  Box<D> box_;  // at the last build (its lengths: a changed box means a rebuild)
  cells::Geometry<D> geometry_;
  cells::Tiling<D> tiling_;
  PairList list_;
  bool built_ = false;
  std::uint64_t generation_ = 0;
  std::vector<std::uint32_t> cell_of_, start_, members_, position_;
  std::array<std::vector<double>, D> xs_;                // positions in cell order, per axis
  std::vector<std::vector<std::uint32_t>> wrapped_;       // per thread: a row's partners across a face
  std::vector<std::vector<cells::Run>> runs_;             // per thread: the stencil runs of the current cell
  RowSplit split_{true};              // the build's rows over the threads (by measured speed)
  std::vector<std::size_t> bounds_;   // ... thread t: particles [bounds_[t], bounds_[t + 1])
  std::vector<std::size_t> caps_, used_, need_, base_;   // per thread: region capacity, use, need, start
  std::vector<std::uint64_t> examined_, counts_;
  std::vector<std::vector<std::uint32_t>> rowbuf_;  // per thread (compact form): the current row
  std::vector<std::vector<std::uint16_t>> words_;   // per thread (compact form): its words
  std::size_t stencil_cells_ = 0;
  double mean_stencil_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "cell-list", modmd::Kind::NeighbourFinder, "1.0",
    "linked cells of a chosen geometry building a half Verlet list with skin (or pairs every step)",
    {modmd::param_float("skin", 0.3, "length", "list radius minus the largest cutoff (mode = verlet)", 0.0),
     modmd::optional_param(modmd::param_string(
         "geometry", std::nullopt,
         "cell shape: square, hexagonal, triangular (2D); cubic, hex-prism, truncated-octahedral (3D); "
         "default square / cubic")),
     modmd::positive(modmd::param_float(
         "cell_size", 1.0 / 3.0, "",
         "cell scale relative to the one at which the touching cells hold every partner (measured fastest: 1/3)", 0.0,
         max_cell_size)),
     modmd::param_string("mode", "verlet",
                         "verlet: half Verlet list with skin, rebuilt on need; cells: pairs from the cells at "
                         "every evaluation (no skin)",
                         {"verlet", "cells"}),
     modmd::param_string("compact", "auto",
                         "store the list as 16-bit differences (2 bytes per pair instead of 4) when every pair force "
                         "reads that form: always, never, or auto (from 100000 particles on)",
                         {"auto", "always", "never"}),
     modmd::param_string("rebuild", "exact",
                         "when to rebuild the list (mode = verlet): exact, once a pair closer than the cutoff is "
                         "missing (or would get the wrong image), checked only for particles beyond skin/2; "
                         "half-skin, as soon as some particle has moved skin/2 (LAMMPS' check yes)",
                         {"exact", "half-skin"}),
     modmd::param_int("sort_every", 20,
                      "re-sort the particles into pencil order at the first list rebuild and then every N builds "
                      "(at a build that was due anyway; 0: never)",
                      0),
     modmd::positive(modmd::param_float(
         "pencil_particles", 65536, "particles",
         "cell numbering and sort order: pencils (blocks of cells across all axes but the last), as few as can be "
         "with a slab of each two list radii thick holding at most this many particles on average"))},
    modmd::factory2<CellList>(), modmd::factory3<CellList>()})
