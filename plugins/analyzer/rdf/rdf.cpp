// Radial distribution function g(r) in 2D and 3D (Allen & Tildesley, 2nd ed., sec. 8.2): on
// each sample every pair i < j at nearest-image distance r < r_max is counted in a histogram of
// `bins` shells; at the end of the run
//   g(r_b) = <2 n_b> / (N rho' V_b),   rho' = (N - 1) / V,
//   V_b = (4 pi / 3)(r_{b+1}^3 - r_b^3) in 3D, pi (r_{b+1}^2 - r_b^2) in 2D,
// averaged over all samples from step `start` on (so g -> 1 exactly for an ideal gas). Written at the end as vector
// observables: `rdf` (g), `rdf_r` (shell centres), `rdf_h` = g - 1 (the total correlation
// function) and `rdf_connected` = rho^2 (g - 1), the connected two-point density correlation
// <rho(0) rho(r)> - rho^2 for r > 0; plus the scalars `rdf_peak_position` and `rdf_peak_height`
// (the first maximum, refined by a parabola through the highest bin and its neighbours).
#include <algorithm>
#include <cmath>
#include <vector>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class Rdf final : public Analyzer<D> {
 public:
  explicit Rdf(const Params& p)
      : rmax_(p.has("r_max") ? p.number("r_max") : 0.0),
        bins_(static_cast<std::size_t>(p.integer("bins"))),
        start_(static_cast<std::uint64_t>(p.integer("start"))) {}

  void setup(const SetupContext<D>& ctx) override {
    double half = 0;
    bool any = false;
    for (int k = 0; k < D; ++k)
      if (ctx.box.periodic(k)) {
        half = any ? std::min(half, 0.5 * ctx.box.length(k)) : 0.5 * ctx.box.length(k);
        any = true;
      }
    if (rmax_ <= 0) {
      if (!any) throw ParamError("r_max", "a box without periodic axes needs an explicit r_max");
      rmax_ = half;
    } else if (any && rmax_ > half + 1e-12) {
      throw ParamError("r_max", "must not exceed half the shortest periodic box length (the nearest image is unique "
                                "only up to there)");
    }
    hist_.assign(bins_, 0.0);
  }

  void sample(const SampleContext<D>& ctx, ObservableSink&) override {
    if (ctx.step < start_) return;
    const auto& P = ctx.particles;
    const std::size_t n = P.size();
    const double r2max = rmax_ * rmax_, inv_dr = static_cast<double>(bins_) / rmax_;
    std::vector<double> h(bins_, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        Vec<D> d;
        for (int k = 0; k < D; ++k) d[k] = P.x[i][k] - P.x[j][k];
        ctx.box.minimum_image(d);
        const double r2 = dot<D>(d, d);
        if (r2 >= r2max) continue;
        const auto b = static_cast<std::size_t>(std::sqrt(r2) * inv_dr);
        if (b < bins_) h[b] += 1.0;
      }
    // normalise per sample (the volume may change between samples)
    const double rho1 = static_cast<double>(n - 1) / ctx.box.volume();
    const double dr = rmax_ / static_cast<double>(bins_);
    for (std::size_t b = 0; b < bins_; ++b) {
      const double r0 = dr * static_cast<double>(b), r1 = r0 + dr;
      const double vb = D == 3 ? 4.0 / 3.0 * M_PI * (r1 * r1 * r1 - r0 * r0 * r0) : M_PI * (r1 * r1 - r0 * r0);
      hist_[b] += 2.0 * h[b] / (static_cast<double>(n) * rho1 * vb);
    }
    rho_sum_ += static_cast<double>(n) / ctx.box.volume();
    ++samples_;
  }

  void save_state(StateArchive& a) const override {
    a.put("histogram", hist_);
    a.put_number("density_sum", rho_sum_);
    a.put_count("samples", samples_);
  }
  void load_state(const StateArchive& a) override {
    if (a.doubles("histogram").size() != bins_) throw std::runtime_error("rdf: the checkpoint has another bin count");
    hist_ = a.doubles("histogram");
    rho_sum_ = a.number("density_sum");
    samples_ = a.count("samples");
  }

  void finish(ObservableSink& out) override {
    if (samples_ == 0) return;
    const double ns = static_cast<double>(samples_), rho = rho_sum_ / ns;
    const double dr = rmax_ / static_cast<double>(bins_);
    std::vector<double> g(bins_), r(bins_), hh(bins_), c(bins_);
    for (std::size_t b = 0; b < bins_; ++b) {
      g[b] = hist_[b] / ns;
      r[b] = dr * (static_cast<double>(b) + 0.5);
      hh[b] = g[b] - 1.0;
      c[b] = rho * rho * hh[b];
    }
    out.vector("rdf", g);
    out.vector("rdf_r", r, "length");
    out.vector("rdf_h", hh);
    out.vector("rdf_connected", c, "1/length^(2D)");
    // first peak: the global maximum of g (for a fluid the first shell is the highest)
    const std::size_t m = static_cast<std::size_t>(std::max_element(g.begin(), g.end()) - g.begin());
    double pos = r[m], height = g[m];
    if (m > 0 && m + 1 < bins_) {
      const double a = g[m - 1], b0 = g[m], cc = g[m + 1], den = a - 2.0 * b0 + cc;
      if (den < 0) {
        const double off = 0.5 * (a - cc) / den;
        pos = r[m] + off * dr;
        height = b0 - 0.25 * (a - cc) * off;
      }
    }
    out.scalar("rdf_peak_position", pos, "length");
    out.scalar("rdf_peak_height", height);
  }

 private:
  double rmax_;
  std::size_t bins_;
  std::uint64_t start_;
  std::vector<double> hist_;
  double rho_sum_ = 0;
  std::uint64_t samples_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "rdf", modmd::Kind::Analyzer, "1.0",
    "radial distribution function g(r) (2D/3D), averaged over the samples, and the connected two-point function",
    {modmd::optional_param(modmd::positive(modmd::param_float(
         "r_max", std::nullopt, "length", "largest distance (default: half the shortest periodic box length)"))),
     modmd::param_int("bins", 200, "number of shells between 0 and r_max", 1, 1000000),
     modmd::param_int("start", 0, "first step that is sampled (skip the equilibration)", 0)},
    modmd::factory2<Rdf>(), modmd::factory3<Rdf>()})
