// Linked cells building a half Verlet list with a skin (digest section 2). Cells of side
// >= (r_c + skin) / 3, so every partner within the list radius lies within three cells; each
// unordered pair of cells is visited once (from the lower cell index), each pair of particles
// within one cell once (i < j). The list is rebuilt when some particle has moved more
// than skin/2 since the last build (then no pair can have come from beyond the list radius).
#include <algorithm>
#include <cmath>
#include <limits>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class CellList final : public NeighbourFinder<D> {
 public:
  explicit CellList(const Params& p) : skin_(p.number("skin")) {}

  double setup(const SetupContext<D>&, double cutoff) override {
    list_.radius = cutoff + skin_;
    return list_.radius;
  }

  bool needs_rebuild(const Particles<D>& p, const Box<D>& box) override {
    if (!built_ || p.generation() != generation_ || box.lengths() != box_lengths_) return true;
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
    // Cell grid: cells of side >= r / kSub, so partners lie within kSub cells in every direction.
    std::array<int, D> nc;
    Vec<D> inv_a, half_L;
    std::size_t ncell = 1;
    for (int k = 0; k < D; ++k) {
      nc[k] = std::clamp(static_cast<int>(std::floor(box.length(k) * kSub / r)), 1, 1 << 16);
      inv_a[k] = nc[k] / box.length(k);
      half_L[k] = box.periodic(k) ? 0.5 * box.length(k) : std::numeric_limits<double>::infinity();
      ncell *= static_cast<std::size_t>(nc[k]);
    }
    if (nc != nc_ || box.lengths() != box_lengths_) {
      nc_ = nc;
      make_stencils(box, r);
    }
    // Counting sort of particles into cells (stable: ascending index within a cell).
    cell_of_.resize(n);
    start_.assign(ncell + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t c = 0;
      for (int k = D - 1; k >= 0; --k) {
        int ck = static_cast<int>(std::floor(p.x[i][k] * inv_a[k]));
        ck = std::clamp(ck, 0, nc[k] - 1);  // non-periodic: outside particles join the edge cell
        c = c * static_cast<std::size_t>(nc[k]) + static_cast<std::size_t>(ck);
      }
      cell_of_[i] = static_cast<std::uint32_t>(c);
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
    for (std::size_t i = 0; i < n; ++i) {
      list_.offset[i] = static_cast<std::uint32_t>(np);
      const std::uint32_t c = cell_of_[i];
      const Vec<D> xi = p.x[i];
      const std::uint32_t own = position_[i];
      std::size_t candidates = 0;
      for (std::uint32_t s = stencil_start_[c]; s < stencil_start_[c + 1]; ++s)
        candidates += start_[runs_[s].last + 1] - start_[runs_[s].first];
      if (list_.j.size() < np + candidates) list_.j.resize(2 * (np + candidates));
      if (wrapped_.size() < candidates) wrapped_.resize(candidates);
      std::uint32_t* out = list_.j.data() + np;
      std::uint32_t* wout = wrapped_.data();
      std::size_t a = 0, w = 0;
      for (std::uint32_t s = stencil_start_[c]; s < stencil_start_[c + 1]; ++s) {
        // the run that starts with the own cell begins after i (pairs i < j within a cell)
        const std::uint32_t m0 = runs_[s].first == c ? own + 1 : start_[runs_[s].first];
        const std::uint32_t m1 = start_[runs_[s].last + 1];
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
      list_.image[i] = static_cast<std::uint32_t>(np + a);
      std::copy(wout, wout + w, out + a);
      np += a + w;
    }
    list_.j.resize(np);
    list_.offset[n] = static_cast<std::uint32_t>(np);
    ++list_.builds;
    x0_ = p.x;
    generation_ = p.generation();
    box_lengths_ = box.lengths();
    built_ = true;
  }

  const PairList& pairs() const override { return list_; }

 private:
  // Cells are cut kSub times finer than the list radius: the pruned stencil then covers less
  // volume than the 3^D cells of side r: the half of the cell swept by a ball of radius r
  // (Steiner) is about 4 r^3 at a = r/3, against 13.5 r^3 for the half stencil of side-r cells.
  // Measured on in.lj (bench/lj): kSub = 2: 6.15 s, 3: 5.93 s, 4: 6.03 s.
  static constexpr int kSub = 3;

  // For every cell: itself and every distinct cell of larger index within kSub cells whose
  // smallest distance to it is below the list radius.
  void make_stencils(const Box<D>& box, double r) {
    std::size_t ncell = 1;
    Vec<D> a;
    for (int k = 0; k < D; ++k) {
      ncell *= static_cast<std::size_t>(nc_[k]);
      a[k] = box.length(k) / nc_[k];
    }
    stencil_start_.assign(ncell + 1, 0);
    runs_.clear();
    constexpr int width = 2 * kSub + 1;
    int total = 1;
    for (int k = 0; k < D; ++k) total *= width;
    std::vector<std::uint32_t> nb;
    for (std::size_t c = 0; c < ncell; ++c) {
      std::array<int, D> cc;
      std::size_t rest = c;
      for (int k = 0; k < D; ++k) {
        cc[k] = static_cast<int>(rest % static_cast<std::size_t>(nc_[k]));
        rest /= static_cast<std::size_t>(nc_[k]);
      }
      nb.clear();
      for (int o = 0; o < total; ++o) {
        int oo = o;
        std::size_t idx = 0, mul = 1;
        bool ok = true;
        double gap2 = 0;
        for (int k = 0; k < D; ++k) {
          const int off = (oo % width) - kSub;
          oo /= width;
          const double gap = std::max(std::abs(off) - 1, 0) * a[k];
          gap2 += gap * gap;
          int ck = cc[k] + off;
          if (ck < 0 || ck >= nc_[k]) {
            if (!box.periodic(k)) {
              ok = false;
              break;
            }
            ck = ((ck % nc_[k]) + nc_[k]) % nc_[k];
          }
          idx += mul * static_cast<std::size_t>(ck);
          mul *= static_cast<std::size_t>(nc_[k]);
        }
        if (ok && gap2 < r * r && idx >= c) nb.push_back(static_cast<std::uint32_t>(idx));
      }
      std::sort(nb.begin(), nb.end());
      nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
      for (std::size_t q = 0; q < nb.size(); ++q) {  // merge cells consecutive in memory into runs
        if (!runs_.empty() && stencil_start_[c] < runs_.size() && runs_.back().last + 1 == nb[q])
          runs_.back().last = nb[q];
        else
          runs_.push_back({nb[q], nb[q]});
      }
      stencil_start_[c + 1] = static_cast<std::uint32_t>(runs_.size());
    }
  }

  double skin_;
  PairList list_;
  bool built_ = false;
  std::uint64_t generation_ = 0;
  Vec<D> box_lengths_{};
  std::vector<Vec<D>> x0_;
  std::array<int, D> nc_{};
  struct Run {
    std::uint32_t first, last;  // cells first..last, consecutive in memory
  };
  std::vector<std::uint32_t> stencil_start_;
  std::vector<Run> runs_;
  std::vector<std::uint32_t> cell_of_, start_, members_, fill_, position_, wrapped_;
  std::vector<Vec<D>> xs_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "cell-list", modmd::Kind::NeighbourFinder, "1.0",
    "linked cells (cubic in 3D, square in 2D) building a half Verlet list with skin, rebuilt on need",
    {modmd::param_float("skin", 0.3, "length", "list radius minus the largest cutoff", 0.0)},
    modmd::factory2<CellList>(), modmd::factory3<CellList>()})
