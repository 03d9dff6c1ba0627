// Uniform gravity (README.md): F_i = m_i g, U = -sum_i m_i g . x_i (positions as stored: wrapped
// into the box along periodic axes, so U is meaningful along open axes only).
#include <modmd/parallel.hpp>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class Gravity final : public Force<D> {
 public:
  explicit Gravity(const Params& p) {
    const auto g = p.numbers("g");
    for (int k = 0; k < D; ++k) g_[k] = g[static_cast<std::size_t>(k)];
  }
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    auto& P = ctx.particles;
    Vec<D>* f = P.f.data();
    const double* im = P.inv_mass.data();
    parallel_for(P.size(), [&](std::size_t i) {
      for (int k = 0; k < D; ++k) f[i][k] += g_[k] / im[i];
    });
    if (!req.energy) return;
    double U = 0;
    for (std::size_t i = 0; i < P.size(); ++i) U -= dot<D>(g_, P.x[i]) / im[i];
    out.energy += U;
  }

 private:
  Vec<D> g_{};
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "gravity", modmd::Kind::Force, "1.0", "uniform gravity F = m g",
    {modmd::param_floats("g", std::nullopt, "length/time^2", "the gravitational acceleration, D components", -1)},
    modmd::factory2<Gravity>(), modmd::factory3<Gravity>()})
