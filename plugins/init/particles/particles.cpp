// Particles listed in the scene: positions (and optionally velocities, radii, masses) as flat
// arrays, D numbers per particle. For small hand-made setups: a colliding pair, a test cluster.
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class ParticlesInit final : public Initializer<D> {
 public:
  explicit ParticlesInit(const Params& p) : x_(p.numbers("positions")) {
    if (x_.empty() || x_.size() % D != 0)
      throw ParamError("positions", "give " + std::to_string(D) + " numbers per particle");
    n_ = x_.size() / D;
    if (p.has("velocities")) {
      v_ = p.numbers("velocities");
      if (v_.size() != x_.size()) throw ParamError("velocities", "give as many numbers as 'positions'");
    }
    if (p.has("radii")) {
      r_ = p.numbers("radii");
      if (r_.size() != n_) throw ParamError("radii", "give one radius per particle");
      for (double r : r_)
        if (!(r > 0)) throw ParamError("radii", "radii must be > 0");
    }
    if (p.has("masses")) {
      m_ = p.numbers("masses");
      if (m_.size() != n_) throw ParamError("masses", "give one mass per particle");
      for (double m : m_)
        if (!(m > 0)) throw ParamError("masses", "masses must be > 0");
    }
  }
  Requirements requirements() const override {
    Requirements r;
    if (!r_.empty()) r.provides = {fields::radius};
    return r;
  }
  void apply(InitContext<D>& ctx) override {
    require_box(ctx.box_set);
    auto& P = ctx.particles;
    for (std::size_t i = 0; i < n_; ++i) {
      Vec<D> x, v{};
      for (int k = 0; k < D; ++k) {
        x[k] = x_[i * D + k];
        if (!v_.empty()) v[k] = v_[i * D + k];
      }
      const std::size_t at = P.add(x, v, m_.empty() ? 1.0 : 1.0 / m_[i]);
      if (!r_.empty()) P.field(fields::radius)[at] = r_[i];
    }
  }
  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override {
    require_box(ctx.box_set);
    return n_;
  }

 private:
  static void require_box(bool box_set) {
    if (!box_set) throw ParamError("positions", "the particles initializer needs a [box] section");
  }
  std::vector<double> x_, v_, r_, m_;
  std::size_t n_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "particles", modmd::Kind::Initializer, "1.0", "particles listed in the scene (positions, velocities, radii, masses)",
    {modmd::param_floats("positions", std::nullopt, "length", "D numbers per particle: x0 y0 [z0] x1 y1 [z1] ..."),
     modmd::optional_param(modmd::param_floats("velocities", std::nullopt, "length/time", "D numbers per particle")),
     modmd::optional_param(modmd::param_floats("radii", std::nullopt, "length", "one radius per particle")),
     modmd::optional_param(modmd::param_floats("masses", std::nullopt, "mass", "one mass per particle (default 1)"))},
    modmd::factory2<ParticlesInit>(), modmd::factory3<ParticlesInit>()})
