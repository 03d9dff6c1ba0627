#pragma once
// Cell tilings for the cell list: the cells are the Voronoi cells of a periodic set of sites (a
// lattice with a basis), which covers the box exactly when the conventional cell is stretched
// to divide the box lengths:
//   square / cubic         simple square / cubic lattice      -> squares / cubes
//   hexagonal              triangular lattice                 -> hexagons (side = spacing / sqrt 3)
//   triangular             honeycomb lattice                  -> equilateral triangles
//   hex-prism              triangular lattice x layers in z   -> hexagonal prisms
//   truncated-octahedral   bcc lattice                        -> truncated octahedra
// The half stencil of a cell is derived, not typed in: every cell whose (exact, CGAL) minimum
// distance to it is below the list radius, kept once per unordered pair by cell index.
// The size: `cell_size` = 1 is the scale at which the cells touching a cell (the one ring)
// already contain every partner, i.e. the smallest gap between non-touching cells equals the
// list radius; smaller cells need larger stencils, derived the same way.
#include <modmd/box.hpp>
#include <algorithm>
#include <string>
#include <vector>

namespace modmd::cells {

template <int D>
double polytope_distance(const std::vector<Vec<D>>& a, const std::vector<Vec<D>>& b);

template <int D>
struct Geometry {
  std::string name;
  Vec<D> conventional;         // edge lengths of the conventional cell at unit scale
  std::vector<Vec<D>> basis;   // sites, in fractions of the conventional cell
};

// Known geometries for dimension D; the first one is the default.
template <int D>
std::vector<Geometry<D>> geometries();

struct Run {
  std::uint32_t first, last;  // cells first..last, consecutive in memory
};

template <int D>
class Tiling {
 public:
  // Sets up cells of the named geometry for list radius r. Periodic axes are tiled exactly;
  // non-periodic axes cover [lo, hi] (the particles' extent) with one spare cell each side.
  // At most max_cells(particles) cells: a box that would need more gets the coarse grid, cubic
  // (square) cells of the smallest common edge that keeps within the cap (coarse()). Positions
  // along an open axis must lie within +-max_coordinate (else std::runtime_error).
  // Cell numbering: pencils, blocks of cells across axes 0 .. D-2 that run the whole length of
  // axis D-1, one after another (axis 0 fastest); within a pencil the cells in grid order (axis
  // 0 fastest, the basis innermost). Pencils are as few as can be with a slab of each two list
  // radii thick holding at most `pencil_particles` of the `particles` (uniform density); 0: one pencil, the
  // plain grid order. (Why: a row's partners lie within a few cell layers of its pencil, not of
  // the whole box: docs/performance.md.)
  void setup(const Geometry<D>& g, double cell_size, double r, const Box<D>& box, const Vec<D>& lo,
             const Vec<D>& hi, double pencil_particles = 0, std::size_t particles = 0);
  std::size_t cells() const { return n_cells_; }
  // The cap on the cells: 16 per particle, at least 2^18 (a small system in a large box), at
  // most 2^30 (cell indices are 32 bits). Boxes of liquid density need about 1.5 per particle.
  static std::size_t max_cells(std::size_t particles) {
    return std::clamp<std::size_t>(16 * particles, std::size_t{1} << 18, std::size_t{1} << 30);
  }
  // 2^1020: the grid's faces then stay finite doubles whatever the cells' edge.
  static constexpr double max_coordinate = 0x1p1020;
  // true: the asked cells would have been more than max_cells; the grid is the coarse one.
  bool coarse() const { return coarse_; }
  // The cell (nearest site) of a position.
  std::uint32_t cell_of(const Vec<D>& x) const;
  // The index of the cell at grid coordinates cc, basis site b.
  std::uint32_t index(const std::array<int, D>& cc, int b) const;
  // Pencils: their number and the first cell of each (pencil_first(pencils()) = cells()).
  std::size_t pencils() const { return pen_base_.size() - 1; }
  std::uint32_t pencil_first(std::size_t P) const { return pen_base_[P]; }
  // Half stencil of cell c as n runs of consecutive cell indices; the first run starts at c.
  // Points into the per-cell table, or (relative mode) into buf, which has room for max_runs().
  const Run* stencil(std::uint32_t c, Run* buf, std::size_t& n) const;
  std::size_t max_runs() const { return max_runs_; }
  // true: the stencil is kept once per basis type as offsets and translated to each cell (every
  // axis periodic and the box at least twice the stencil's reach); false: a table of runs per
  // cell (boxes with open axes or too few cells for the offsets to be distinct).
  bool relative() const { return relative_; }
  // Forces the per-cell table even where the relative stencil applies (tests compare the two).
  void use_table(bool on) { force_table_ = on; }
  std::size_t table_bytes() const { return runs_.capacity() * sizeof(Run) + start_.capacity() * sizeof(std::uint32_t); }
  // Volume (area) of one cell, number of cells in the half stencil of each basis type.
  double cell_volume() const { return cell_volume_; }
  double mean_half_stencil() const;  // averaged over cells, own cell included
  const std::array<int, D>& grid() const { return n_; }
  std::size_t basis_count() const { return geom_.basis.size(); }
  const Vec<D>& conventional_cell() const { return A_; }  // actual edge lengths
  // Lower corner of the tiled region: conventional cell cc spans origin + cc A .. origin + (cc + 1) A.
  const Vec<D>& origin() const { return origin_; }
  // One site per conventional cell, at its centre: the cells are the conventional cells.
  bool simple() const { return simple_; }
  // Scale at which the one ring suffices, in units of the list radius (for docs and tests).
  double one_ring_scale() const { return one_ring_; }

 private:
  struct Offset {
    std::array<int, D> d;  // conventional-cell offset
    int basis;             // basis index of the other cell
  };
  void derive_offsets(const Geometry<D>& g, const Vec<D>& A, double r);
  void expand(const Box<D>& box);
  void make_relative();
  void make_pencils(double pencil_particles, std::size_t particles, double r);
  // grid coordinates, basis site and pencil of cell c
  void decode(std::uint32_t c, std::array<int, D>& cc, int& b, std::size_t& P) const;

  Geometry<D> geom_;
  Vec<D> A_{};       // actual conventional cell edges
  Vec<D> origin_{};  // lower corner of the tiled region
  std::array<int, D> n_{};
  std::array<bool, D> periodic_{};
  std::size_t n_cells_ = 0;
  double cell_volume_ = 0, one_ring_ = 0;
  bool simple_ = false;  // one site per conventional cell at its centre: cell_of is a floor
  bool coarse_ = false;
  std::vector<std::vector<Offset>> offsets_;  // per basis type
  // relative mode: per basis type, the half stencil as ranges of in-row offsets (in memory
  // order: x-cell * basis count + basis) on rows displaced by d[1..D-1] conventional cells
  struct RowRange {
    std::array<int, D> d;  // d[0] unused
    int lo, hi;            // in-row offsets relative to the own cell, inclusive
  };
  std::vector<std::vector<RowRange>> rel_;
  // the same ranges as cell-index shifts, for cells at least reach_ cells from every face of
  // their pencil; per pencil shape (widths: n / parts rounded down or up on each axis) and basis
  std::vector<std::vector<std::vector<std::array<std::int64_t, 2>>>> shift_;
  // pencils: per axis (but the last) how many, the first grid coordinate of each (and the
  // end), the pencil of each coordinate; per pencil the first cell index (and the end)
  std::array<int, D> parts_{};
  std::array<std::vector<int>, D> pen_lo_, pen_of_;
  // per in-row position (cell along axis 0 times basis count plus basis site) its pencil along
  // axis 0 (stencil(): the faces a row's range crosses, without a division per piece)
  std::vector<int> pen_of_pos_;
  std::array<int, D> wmin_{};  // the narrower pencil width per axis (a shape's index bit: wider)
  std::vector<std::uint32_t> pen_base_{0};
  std::vector<std::uint8_t> pen_shape_;  // per pencil: its shape (index into shift_)
  std::array<int, D> reach_{}, shift_grid_{};
  bool relative_ = false, force_table_ = false;
  std::size_t max_runs_ = 0;
  std::size_t expanded_cells_ = 0;  // cell count the table below was expanded for (0: none)
  std::vector<std::uint32_t> start_;
  std::vector<Run> runs_;
  // cache of the derivation
  Vec<D> derived_A_{};
  double derived_r_ = -1;
  std::string derived_name_;
};

}  // namespace modmd::cells
