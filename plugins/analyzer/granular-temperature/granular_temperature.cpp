// Granular temperature (thesis ch. 3.1; docs/granular-observables.md): the kinetic energy
// per particle of the velocity fluctuations about the mean flow.
//   granular_temperature_global = (1/2) (<v^2> - |<v>|^2)            (the thesis' form, per particle)
//   granular_temperature        = (1/(2N)) sum_i |v_i - u_b(i)|^2,   u_b the mean velocity of the
//                                 slab b(i) of particle i; `bins` slabs along `gradient`
// <.> are number averages (weighting = "number", the thesis with m = 1). weighting = "mass":
//   (1/(2N)) sum_i m_i |v_i - U|^2 with U = sum m v / sum m (global, or per slab): the
//   fluctuation kinetic energy per particle; identical to the number form for equal unit masses.
#include <algorithm>
#include <cmath>
#include <modmd/plugin.hpp>
#include <string>
#include <vector>

namespace {
using namespace modmd;

template <int D>
class GranularTemperature final : public Analyzer<D> {
 public:
  explicit GranularTemperature(const Params& p)
      : bins_(static_cast<std::size_t>(p.integer("bins"))),
        mass_(p.string("weighting") == "mass"),
        profiles_(p.boolean("profiles")) {
    const std::string& g = p.string("gradient");
    if (g.size() != 1 || g[0] < 'x' || g[0] >= 'x' + D)
      throw ParamError("gradient", "'" + g + "' is not an axis of a " + std::to_string(D) + "D scene");
    grad_ = g[0] - 'x';
  }
  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    const auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (n == 0) return;
    const double L = ctx.box.length(grad_);
    const bool periodic = ctx.box.periodic(grad_);
    const double B = static_cast<double>(bins_);
    // pass 1: weights and momenta, global and per slab
    w_.assign(bins_, 0.0);
    mom_.assign(bins_ * D, 0.0);
    bin_.resize(n);
    double W = 0;
    Vec<D> mom{};
    for (std::size_t i = 0; i < n; ++i) {
      // unwrapped positions are folded into the box on a periodic axis, clamped to the end slabs otherwise
      const double u = periodic ? P.x[i][grad_] - L * std::floor(P.x[i][grad_] / L) : P.x[i][grad_];
      auto b = static_cast<std::ptrdiff_t>(u / L * B);
      b = std::clamp<std::ptrdiff_t>(b, 0, static_cast<std::ptrdiff_t>(bins_) - 1);
      bin_[i] = static_cast<std::uint32_t>(b);
      const double w = mass_ ? 1.0 / P.inv_mass[i] : 1.0;
      W += w;
      w_[b] += w;
      for (int k = 0; k < D; ++k) {
        mom[k] += w * P.v[i][k];
        mom_[b * D + k] += w * P.v[i][k];
      }
    }
    for (std::size_t b = 0; b < bins_; ++b)
      if (w_[b] > 0)
        for (int k = 0; k < D; ++k) mom_[b * D + k] /= w_[b];  // now the slab mean velocity
    for (int k = 0; k < D; ++k) mom[k] /= W;
    // pass 2: fluctuations (two passes: no cancellation of <v^2> - <v>^2)
    double tg = 0, tl = 0;
    tb_.assign(bins_, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double w = mass_ ? 1.0 / P.inv_mass[i] : 1.0;
      const std::size_t b = bin_[i];
      double dg = 0, dl = 0;
      for (int k = 0; k < D; ++k) {
        const double a = P.v[i][k] - mom[k], c = P.v[i][k] - mom_[b * D + k];
        dg += a * a;
        dl += c * c;
      }
      tg += w * dg;
      tl += w * dl;
      tb_[b] += w * dl;
    }
    const double nn = static_cast<double>(n);
    out.scalar("granular_temperature", 0.5 * tl / nn, "energy");
    out.scalar("granular_temperature_global", 0.5 * tg / nn, "energy");
    if (profiles_) {
      std::vector<double> cnt(bins_, 0.0);
      for (std::size_t i = 0; i < n; ++i) cnt[bin_[i]] += 1;
      for (std::size_t b = 0; b < bins_; ++b) tb_[b] = cnt[b] > 0 ? 0.5 * tb_[b] / cnt[b] : 0.0;
      out.vector("granular_temperature_profile", tb_, "energy");
      out.vector("flow_profile", mom_, "length/time");
    }
  }

 private:
  std::size_t bins_;
  bool mass_, profiles_;
  int grad_ = 0;
  std::vector<double> w_, mom_, tb_;
  std::vector<std::uint32_t> bin_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "granular-temperature", modmd::Kind::Analyzer, "1.0",
    "granular temperature: velocity fluctuations about the mean flow, global and in slabs along the gradient",
    {modmd::param_string("gradient", "x", "axis along which the slabs are stacked", {"x", "y", "z"}),
     modmd::param_int("bins", 20, "number of slabs for the local mean flow", 1, 1'000'000),
     modmd::param_string("weighting", "number", "number: the thesis' <v^2> - <v>^2; mass: mass-weighted",
                         {"number", "mass"}),
     modmd::param_bool("profiles", false,
                       "also write the vectors granular_temperature_profile (per slab) and flow_profile "
                       "(slab mean velocities, bins x D)")},
    modmd::factory2<GranularTemperature>(), modmd::factory3<GranularTemperature>()})
