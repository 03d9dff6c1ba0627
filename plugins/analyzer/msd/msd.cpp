// Mean square and mean absolute displacement from unwrapped positions (x + image * L) relative to
// the positions at the first sample at or after step `start`, and the self-diffusion coefficient
// from both estimators of the thesis (ch. 2.4; docs/granular-observables.md), fitted at the end of the run:
//   <dx^2>   = 2 d D t                        ->  D = (1 / (2 d)) d<dx^2>/dt
//   <|dx|>^2 = 4 c_d D t, c_d = (Gamma((d+1)/2) / Gamma(d/2))^2
//                                             ->  D = (1 / (4 c_d)) d(<|dx|>^2)/dt
// for a d-dimensional Gaussian displacement (per-component variance 2 D t): d = 3: c = 4/pi,
// D = (pi/16) d<|dx|>^2/dt; d = 2: c = pi/4, <|dx|> = sqrt(pi D t), D = (1/pi) d<|dx|>^2/dt;
// d = 1: c = 1/pi, D = (pi/4) d<|dx|>^2/dt. The `_transverse` versions use the displacement
// components other than `flow_axis` (d = D - 1), free of the shear's mean flow.
// Reference positions are kept by particle id, so re-sorting (indices change) does not matter;
// the index -> reference map is rebuilt whenever Particles::generation() changes.
#include <algorithm>
#include <cmath>
#include <limits>
#include <modmd/plugin.hpp>
#include <numeric>
#include <string>
#include <vector>

namespace {
using namespace modmd;

// Least-squares slope of y(t) over the points with t >= t_from (NaN with fewer than 2 points).
double slope(const std::vector<double>& t, const std::vector<double>& y, double t_from, bool square) {
  double st = 0, sy = 0;
  std::size_t m = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t_from) {
      st += t[k];
      sy += square ? y[k] * y[k] : y[k];
      ++m;
    }
  if (m < 2) return std::numeric_limits<double>::quiet_NaN();
  const double tm = st / static_cast<double>(m), ym = sy / static_cast<double>(m);
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] >= t_from) {
      const double yk = square ? y[k] * y[k] : y[k];
      sxy += (t[k] - tm) * (yk - ym);
      sxx += (t[k] - tm) * (t[k] - tm);
    }
  return sxx > 0 ? sxy / sxx : std::numeric_limits<double>::quiet_NaN();
}

double abs_factor(int d) {  // c_d: <|dx|>^2 = 4 c_d D t
  const double g = std::tgamma(0.5 * (d + 1)) / std::tgamma(0.5 * d);
  return g * g;
}

template <int D>
class Msd final : public Analyzer<D> {
 public:
  explicit Msd(const Params& p)
      : start_(static_cast<std::uint64_t>(p.integer("start"))), fit_from_(p.number("fit_from")) {
    const std::string f = p.has("flow_axis") ? p.string("flow_axis") : std::string(D == 3 ? "z" : "y");
    if (f == "none") {
      flow_ = -1;
    } else {
      if (f.size() != 1 || f[0] < 'x' || f[0] >= 'x' + D)
        throw ParamError("flow_axis", "'" + f + "' is not an axis of a " + std::to_string(D) + "D scene (or \"none\")");
      flow_ = f[0] - 'x';
    }
  }
  Requirements requirements() const override {
    Requirements r;
    r.image = true;
    return r;
  }

  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    if (ctx.step < start_) return;
    const auto& P = ctx.particles;
    const std::size_t n = P.size();
    const Vec<D>& L = ctx.box.lengths();
    if (!started_) {  // reference positions, in id order
      std::vector<std::uint32_t> o(n);
      std::iota(o.begin(), o.end(), 0u);
      std::sort(o.begin(), o.end(), [&](auto a, auto b) { return P.id[a] < P.id[b]; });
      ref_id_.resize(n);
      ref_x_.resize(n * D);
      for (std::size_t s = 0; s < n; ++s) {
        ref_id_[s] = P.id[o[s]];
        const Vec<D> u = unwrapped(P, o[s], L);
        for (int k = 0; k < D; ++k) ref_x_[s * D + k] = u[k];
      }
      started_ = true;
      t0_ = ctx.time;
      cache_ok_ = false;
    } else if (!t_.empty() && ctx.step <= last_step_) {
      return;  // the same step again (a continued run samples its first step once more)
    }
    if (!cache_ok_ || gen_ != P.generation() || inv_.size() != n) rebuild_slots(P);
    // sums in id order: the result does not depend on how the particles are sorted
    double s2 = 0, s1 = 0, s2t = 0, s1t = 0;
    for (std::size_t s = 0; s < n; ++s) {
      const Vec<D> u = unwrapped(P, inv_[s], L);
      const double* r = &ref_x_[s * D];
      double a2 = 0, f2 = 0;
      for (int k = 0; k < D; ++k) {
        const double d = u[k] - r[k];
        a2 += d * d;
        if (k == flow_) f2 = d * d;
      }
      s2 += a2;
      s1 += std::sqrt(a2);
      s2t += a2 - f2;
      s1t += std::sqrt(std::max(0.0, a2 - f2));
    }
    const double nn = static_cast<double>(n);
    const double msd = s2 / nn, mad = s1 / nn;
    out.scalar("msd", msd, "length^2");
    out.scalar("mean_abs_displacement", mad, "length");
    t_.push_back(ctx.time - t0_);
    msd_.push_back(msd);
    mad_.push_back(mad);
    if (flow_ >= 0) {
      out.scalar("msd_transverse", s2t / nn, "length^2");
      out.scalar("mean_abs_displacement_transverse", s1t / nn, "length");
      msdt_.push_back(s2t / nn);
      madt_.push_back(s1t / nn);
    }
    last_step_ = ctx.step;
  }

  void finish(ObservableSink& out) override {
    const double from = t_.empty() ? 0.0 : fit_from_ * t_.back();
    out.scalar("diffusion_msd", slope(t_, msd_, from, false) / (2.0 * D), "length^2/time");
    out.scalar("diffusion_abs", slope(t_, mad_, from, true) / (4.0 * abs_factor(D)), "length^2/time");
    if (flow_ >= 0) {
      out.scalar("diffusion_msd_transverse", slope(t_, msdt_, from, false) / (2.0 * (D - 1)), "length^2/time");
      out.scalar("diffusion_abs_transverse", slope(t_, madt_, from, true) / (4.0 * abs_factor(D - 1)),
                 "length^2/time");
    }
  }

  void save_state(StateArchive& a) const override {
    a.put_count("started", started_ ? 1 : 0);
    a.put_count("last_step", last_step_);
    a.put_number("t0", t0_);
    a.put("ref_id", ref_id_);
    a.put("ref_x", ref_x_);
    a.put("t", t_);
    a.put("msd", msd_);
    a.put("mad", mad_);
    a.put("msd_transverse", msdt_);
    a.put("mad_transverse", madt_);
  }
  void load_state(const StateArchive& a) override {
    started_ = a.count("started") != 0;
    last_step_ = a.count("last_step");
    t0_ = a.number("t0");
    ref_id_ = a.i64("ref_id");
    ref_x_ = a.doubles("ref_x");
    t_ = a.doubles("t");
    msd_ = a.doubles("msd");
    mad_ = a.doubles("mad");
    msdt_ = a.doubles("msd_transverse");
    madt_ = a.doubles("mad_transverse");
    if (ref_x_.size() != ref_id_.size() * D || msd_.size() != t_.size() || mad_.size() != t_.size())
      throw std::runtime_error("msd: inconsistent checkpoint state (array sizes)");
    cache_ok_ = false;
  }

 private:
  static Vec<D> unwrapped(const Particles<D>& P, std::size_t i, const Vec<D>& L) {
    Vec<D> u = P.x[i];
    if (P.has_image())
      for (int k = 0; k < D; ++k) u[k] += static_cast<double>(P.image[i][k]) * L[k];
    return u;
  }
  void rebuild_slots(const Particles<D>& P) {
    const std::size_t n = P.size();
    if (n != ref_id_.size())
      throw RunError("msd: the number of particles changed from " + std::to_string(ref_id_.size()) + " to " +
                     std::to_string(n));
    inv_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      auto it = std::lower_bound(ref_id_.begin(), ref_id_.end(), P.id[i]);
      if (it == ref_id_.end() || *it != P.id[i])
        throw RunError("msd: particle id " + std::to_string(P.id[i]) + " has no reference position");
      inv_[static_cast<std::size_t>(it - ref_id_.begin())] = static_cast<std::uint32_t>(i);
    }
    gen_ = P.generation();
    cache_ok_ = true;
  }

  std::uint64_t start_;
  double fit_from_;
  int flow_ = -1;
  bool started_ = false;
  double t0_ = 0;
  std::uint64_t last_step_ = 0;
  std::vector<std::int64_t> ref_id_;
  std::vector<double> ref_x_;
  std::vector<double> t_, msd_, mad_, msdt_, madt_;
  // reference slot (id order) -> particle index, valid for one particles generation
  std::vector<std::uint32_t> inv_;
  std::uint64_t gen_ = 0;
  bool cache_ok_ = false;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "msd", modmd::Kind::Analyzer, "1.0",
    "mean square / mean absolute displacement (unwrapped, by id) and diffusion coefficients from both estimators",
    {modmd::param_int("start", 0, "reference positions from the first sample at or after this step", 0),
     modmd::optional_param(modmd::param_string(
         "flow_axis", std::nullopt,
         "axis of the mean flow left out of the _transverse observables (default z in 3D, y in 2D; \"none\": no "
         "transverse observables)",
         {"x", "y", "z", "none"})),
     modmd::param_float("fit_from", 0.5, "",
                        "the diffusion fit uses the samples with t - t_start >= fit_from * (t_end - t_start)", 0.0,
                        1.0)},
    modmd::factory2<Msd>(), modmd::factory3<Msd>()})
