// Coordination number: the mean number of particles j with r_ij < contact * (R_i + R_j)
// (minimum image), i.e. 2 * #contacts / N, and the fraction of rattlers, particles with fewer
// than D + 1 contacts (one pass, no iterative removal: the packing analyzer does that).
// Radii from the `radius` field if the particles have it, else the `radius` parameter.
// Pairs from a cell binning with cells of at least the largest contact distance: O(N).
#include <algorithm>
#include <cmath>
#include <limits>
#include <modmd/plugin.hpp>
#include <string>
#include <vector>

namespace {
using namespace modmd;

template <int D>
class Coordination final : public Analyzer<D> {
 public:
  explicit Coordination(const Params& p) : contact_(p.number("contact")) {
    if (p.has("radius")) radius_ = p.number("radius");
  }
  Requirements requirements() const override {
    Requirements r;
    if (!(radius_ > 0)) r.fields = {fields::radius};  // without the parameter the field is needed
    return r;
  }
  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    const auto& P = ctx.particles;
    const auto& box = ctx.box;
    const std::size_t n = P.size();
    if (n == 0) return;
    const double* field = P.has_field(fields::radius) ? P.field(fields::radius).data() : nullptr;
    R_.resize(n);
    double rmax = 0;
    for (std::size_t i = 0; i < n; ++i) {
      R_[i] = field ? field[i] : radius_;
      rmax = std::max(rmax, R_[i]);
    }
    const double rc = 2.0 * rmax * contact_;
    // cells: at least rc wide, at most about n cells in all
    std::array<int, D> nc;
    std::array<double, D> lo, w;
    std::size_t ncell = 1;
    for (int k = 0; k < D; ++k) {
      if (box.periodic(k)) {
        if (box.length(k) < 2.0 * rc)
          throw RunError("coordination: the periodic box (" + std::to_string(box.length(k)) +
                         ") is shorter than twice the largest contact distance (" + std::to_string(rc) + ")");
        lo[k] = 0;
        nc[k] = std::max(1, static_cast<int>(std::floor(box.length(k) / rc)));
        w[k] = box.length(k) / nc[k];
      } else {  // the extent of the particles
        double a = std::numeric_limits<double>::infinity(), b = -a;
        for (std::size_t i = 0; i < n; ++i) a = std::min(a, P.x[i][k]), b = std::max(b, P.x[i][k]);
        lo[k] = a;
        nc[k] = std::max(1, static_cast<int>(std::floor((b - a) / rc)));
        w[k] = std::max((b - a) / nc[k], rc);
      }
    }
    // coarsen until the grid has at most ~2n cells (dilute systems)
    for (;;) {
      ncell = 1;
      for (int k = 0; k < D; ++k) ncell *= static_cast<std::size_t>(nc[k]);
      if (ncell <= 2 * n + 8) break;
      int kmax = 0;
      for (int k = 1; k < D; ++k) kmax = nc[k] > nc[kmax] ? k : kmax;
      const double len = w[kmax] * nc[kmax];
      nc[kmax] = std::max(1, nc[kmax] / 2);
      w[kmax] = len / nc[kmax];
    }
    head_.assign(ncell, -1);
    next_.resize(n);
    cell_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t c = 0;
      for (int k = D - 1; k >= 0; --k) {
        double u = P.x[i][k] - lo[k];
        if (box.periodic(k)) u -= box.length(k) * std::floor(u / box.length(k));
        const int ck = std::clamp(static_cast<int>(u / w[k]), 0, nc[k] - 1);
        cell_[i][k] = ck;
        c = c * static_cast<std::size_t>(nc[k]) + static_cast<std::size_t>(ck);
      }
      next_[i] = head_[c];
      head_[c] = static_cast<std::int64_t>(i);
    }
    // distinct neighbour offsets per axis: {-1, 0, 1}, fewer when the axis has 1 or 2 cells
    std::array<std::vector<int>, D> offs;
    for (int k = 0; k < D; ++k) {
      if (box.periodic(k) && nc[k] == 1) offs[k] = {0};
      else if (box.periodic(k) && nc[k] == 2) offs[k] = {0, 1};
      else offs[k] = {-1, 0, 1};
    }
    cnt_.assign(n, 0);
    const double c2 = contact_ * contact_;
    std::size_t contacts = 0;
    for (std::size_t i = 0; i < n; ++i) {
      std::array<std::size_t, D> idx{};
      for (;;) {  // odometer over the stencil
        std::size_t c = 0;
        bool inside = true;
        for (int k = D - 1; k >= 0; --k) {
          int ck = cell_[i][k] + offs[k][idx[k]];
          if (box.periodic(k)) ck = (ck + nc[k]) % nc[k];
          else if (ck < 0 || ck >= nc[k]) inside = false;
          c = c * static_cast<std::size_t>(nc[k]) + static_cast<std::size_t>(std::clamp(ck, 0, nc[k] - 1));
        }
        if (inside)
          for (std::int64_t j = head_[c]; j >= 0; j = next_[static_cast<std::size_t>(j)]) {
            const auto jj = static_cast<std::size_t>(j);
            if (jj <= i) continue;
            const Vec<D> d = box.displacement_exact(P.x[i], P.x[jj]);
            const double s = R_[i] + R_[jj];
            if (dot<D>(d, d) < c2 * s * s) {
              ++cnt_[i];
              ++cnt_[jj];
              ++contacts;
            }
          }
        int k = 0;
        while (k < D && ++idx[k] == offs[k].size()) idx[k++] = 0;
        if (k == D) break;
      }
    }
    std::size_t rattlers = 0;
    for (std::size_t i = 0; i < n; ++i) rattlers += cnt_[i] < D + 1 ? 1 : 0;
    const double nn = static_cast<double>(n);
    out.scalar("coordination_number", 2.0 * static_cast<double>(contacts) / nn, "");
    out.scalar("rattler_fraction", static_cast<double>(rattlers) / nn, "");
  }

 private:
  double contact_;
  double radius_ = 0;
  std::vector<double> R_;
  std::vector<std::int64_t> head_, next_;
  std::vector<std::array<int, D>> cell_;
  std::vector<int> cnt_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "coordination", modmd::Kind::Analyzer, "1.0",
    "coordination number (neighbours with r < contact (R_i + R_j)) and rattler fraction (< D + 1 contacts)",
    {modmd::positive(modmd::param_float("contact", 1.0 + 1e-9, "",
                                        "contact when r < contact * (R_i + R_j); the 1e-9 above 1 counts touching "
                                        "spheres whose distance is rounded")),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "radius", std::nullopt, "length", "radius of every particle when the particles have no radius field")))},
    modmd::factory2<Coordination>(), modmd::factory3<Coordination>()})
