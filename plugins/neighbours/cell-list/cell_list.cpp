// Linked cells building a half Verlet list with a skin (digest section 2). Cells of side
// >= (r_c + skin) / 3, so every partner within the list radius lies within three cells; each
// unordered pair of cells is visited once (from the lower cell index), each pair of particles
// within one cell once (i < j). The list is rebuilt when some particle has moved more
// than skin/2 since the last build (then no pair can have come from beyond the list radius).
#include <algorithm>
#include <cmath>
#include <limits>
#include <modmd/plugin.hpp>

#include "tiling.hpp"

namespace {
using namespace modmd;

template <int D>
class CellList final : public NeighbourFinder<D> {
 public:
  explicit CellList(const Params& p)
      : skin_(p.number("skin")),
        cell_size_(p.number("cell_size")),
        cells_mode_(p.string("mode") == "cells"),
        sort_every_(p.integer("sort_every")) {
    const std::string name = p.has("geometry") ? p.string("geometry") : cells::geometries<D>().front().name;
    std::string known;
    for (const auto& g : cells::geometries<D>()) {
      if (g.name == name) geometry_ = g;
      known += (known.empty() ? "" : ", ") + g.name;
    }
    if (geometry_.name.empty())
      throw ParamError("geometry", "'" + name + "' is not a " + std::to_string(D) + "D cell geometry; choose one of " + known);
    if (cells_mode_) skin_ = 0;  // pairs from the cells at every evaluation: no skin needed
  }

  double setup(const SetupContext<D>&, double cutoff) override {
    list_.radius = cutoff + skin_;
    return list_.radius;
  }

  bool needs_rebuild(const Particles<D>& p, const Box<D>& box) override {
    if (cells_mode_ || !built_ || p.generation() != generation_ || box.lengths() != box_lengths_) return true;
    const double lim2 = 0.25 * skin_ * skin_;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec<D> d = box.displacement(p.x[i], x0_[i]);
      if (dot<D>(d, d) > lim2) return true;
    }
    return false;
  }

  void build(const Particles<D>& p, const Box<D>& box) override {
    const std::size_t n = p.size();
    const double r = list_.radius, r2 = r * r;
    Vec<D> half_L;
    // The tiling: for non-periodic axes it covers the particles' current extent.
    Vec<D> lo, hi;
    for (int k = 0; k < D; ++k) {
      lo[k] = std::numeric_limits<double>::infinity();
      hi[k] = -lo[k];
      half_L[k] = box.periodic(k) ? 0.5 * box.length(k) : std::numeric_limits<double>::infinity();
    }
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) {
        lo[k] = std::min(lo[k], p.x[i][k]);
        hi[k] = std::max(hi[k], p.x[i][k]);
      }
    tiling_.setup(geometry_, cell_size_, r, box, lo, hi);
    const std::size_t ncell = tiling_.cells();
    // Counting sort of particles into cells (stable: ascending index within a cell).
    cell_of_.resize(n);
    start_.assign(ncell + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t c = tiling_.cell_of(p.x[i]);
      cell_of_[i] = c;
      ++start_[c + 1];
    }
    for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
    members_.resize(n);
    fill_.assign(start_.begin(), start_.end() - 1);
    position_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      position_[i] = fill_[cell_of_[i]]++;
      members_[position_[i]] = static_cast<std::uint32_t>(i);
    }
    xs_.resize(n);  // positions in cell order: the candidate loop streams through memory
    for (std::size_t m = 0; m < n; ++m) xs_[m] = p.x[members_[m]];

    // The half list, particle by particle; within a row the partners whose plain difference is
    // the nearest image come first (see PairList). Candidates come in runs of cells that are
    // consecutive in memory; the loop over a run is branch-free (every candidate is written,
    // the fill counters advance only for pairs within the radius).
    list_.offset.resize(n + 1);
    list_.image.resize(n);
    std::size_t np = 0;
    std::uint64_t examined = 0;
    for (std::size_t i = 0; i < n; ++i) {
      list_.offset[i] = static_cast<std::uint32_t>(np);
      const std::uint32_t c = cell_of_[i];
      const Vec<D> xi = p.x[i];
      const std::uint32_t own = position_[i];
      std::size_t candidates = 0;
      const cells::Run* rb = tiling_.stencil_begin(c);
      const cells::Run* re = tiling_.stencil_end(c);
      for (const cells::Run* run = rb; run != re; ++run) candidates += start_[run->last + 1] - start_[run->first];
      if (list_.j.size() < np + candidates) list_.j.resize(2 * (np + candidates));
      if (wrapped_.size() < candidates) wrapped_.resize(candidates);
      std::uint32_t* out = list_.j.data() + np;
      std::uint32_t* wout = wrapped_.data();
      std::size_t a = 0, w = 0;
      for (const cells::Run* run = rb; run != re; ++run) {
        // the run that starts with the own cell begins after i (pairs i < j within a cell)
        const std::uint32_t m0 = run->first == c ? own + 1 : start_[run->first];
        const std::uint32_t m1 = start_[run->last + 1];
        for (std::uint32_t m = m0; m < m1; ++m) {
          Vec<D> d;
          bool plain = true;
          for (int k = 0; k < D; ++k) {
            d[k] = xi[k] - xs_[m][k];
            plain &= std::fabs(d[k]) <= half_L[k];
          }
          box.minimum_image(d);
          const bool in = dot<D>(d, d) < r2;
          const std::uint32_t j = members_[m];
          out[a] = j;
          wout[w] = j;
          a += in & plain;
          w += in & !plain;
        }
      }
      examined += candidates - (own + 1 - start_[c]);
      list_.image[i] = static_cast<std::uint32_t>(np + a);
      std::copy(wout, wout + w, out + a);
      np += a + w;
    }
    list_.j.resize(np);
    list_.offset[n] = static_cast<std::uint32_t>(np);
    list_.candidates = examined;
    list_.cells = tiling_.cells();
    list_.stencil = tiling_.mean_half_stencil();
    ++list_.builds;
    x0_ = p.x;
    generation_ = p.generation();
    box_lengths_ = box.lengths();
    built_ = true;
  }

  const PairList& pairs() const override { return list_; }

  // Checkpoints: the list itself and the positions it was built at, so that a continued run
  // uses the very same pairs in the same order (bit-identical forces).
  void save_state(StateArchive& a) const override {
    a.put("offset", widen(list_.offset));
    a.put("image", widen(list_.image));
    a.put("j", widen(list_.j));
    a.put("members", widen(members_));
    a.put("counters", std::vector<std::uint64_t>{list_.builds, list_.candidates, list_.cells, sorted_at_, generation_,
                                                 built_ ? 1u : 0u});
    a.put("stencil", std::vector<double>{list_.stencil});
    std::vector<double> x0(x0_.size() * D), L(D);
    for (std::size_t i = 0; i < x0_.size(); ++i)
      for (int k = 0; k < D; ++k) x0[i * D + k] = x0_[i][k];
    for (int k = 0; k < D; ++k) L[k] = box_lengths_[k];
    a.put("x0", std::move(x0));
    a.put("box_lengths", std::move(L));
  }
  void load_state(const StateArchive& a) override {
    list_.offset = narrow(a.u64("offset"));
    list_.image = narrow(a.u64("image"));
    list_.j = narrow(a.u64("j"));
    members_ = narrow(a.u64("members"));
    const auto& c = a.u64("counters");
    if (c.size() != 6) throw std::runtime_error("cell-list: malformed counters");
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
    x0_.resize(x0.size() / D);
    for (std::size_t i = 0; i < x0_.size(); ++i)
      for (int k = 0; k < D; ++k) x0_[i][k] = x0[i * D + k];
    for (int k = 0; k < D; ++k) box_lengths_[k] = L[k];
  }

  // Re-sorting by cell every `sort_every` builds: the order of the last build's counting sort.
  bool sort_due() const override {
    return sort_every_ > 0 && built_ && list_.builds - sorted_at_ >= static_cast<std::uint64_t>(sort_every_) &&
           members_.size() == x0_.size();
  }
  void sort_order(const Particles<D>& p, std::vector<std::uint32_t>& order) override {
    order.assign(members_.begin(), members_.end());
    if (order.size() != p.size()) order.clear();
    sorted_at_ = list_.builds + 1;  // the reorder itself forces the next build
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
  std::int64_t sort_every_ = 0;
  std::uint64_t sorted_at_ = 0;
  cells::Geometry<D> geometry_;
  cells::Tiling<D> tiling_;
  PairList list_;
  bool built_ = false;
  std::uint64_t generation_ = 0;
  Vec<D> box_lengths_{};
  std::vector<Vec<D>> x0_;
  std::vector<std::uint32_t> cell_of_, start_, members_, fill_, position_, wrapped_;
  std::vector<Vec<D>> xs_;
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
         "cell scale relative to the one at which the touching cells hold every partner (measured fastest: 1/3)")),
     modmd::param_string("mode", "verlet",
                         "verlet: half Verlet list with skin, rebuilt on need; cells: pairs from the cells at "
                         "every evaluation (no skin)",
                         {"verlet", "cells"}),
     modmd::param_int("sort_every", 0, "re-sort the particles by cell every N list builds (0: never)", 0)},
    modmd::factory2<CellList>(), modmd::factory3<CellList>()})
