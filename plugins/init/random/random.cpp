// Uniformly random positions (an ideal-gas configuration) in the box.
#include <cmath>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class RandomInit final : public Initializer<D> {
 public:
  explicit RandomInit(const Params& p) : count_(p.integer("count")), mass_(p.number("mass")) {
    if (p.has("density")) density_ = p.number("density");
  }
  void apply(InitContext<D>& ctx) override {
    set_box(ctx.box, ctx.box_set);
    for (std::int64_t n = 0; n < count_; ++n) {
      Vec<D> x;
      for (int k = 0; k < D; ++k) x[k] = ctx.rng.uniform() * ctx.box.length(k);
      ctx.particles.add(x, Vec<D>{}, 1.0 / mass_);
    }
  }
  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override {
    set_box(ctx.box, ctx.box_set);
    return static_cast<std::size_t>(count_);
  }

 private:
  void set_box(Box<D>& box, bool& box_set) const {
    if (density_ > 0) {  // a cube (square) of the volume count / density
      const double L = std::pow(static_cast<double>(count_) / density_, 1.0 / D);
      Vec<D> l;
      std::array<bool, D> per;
      for (int k = 0; k < D; ++k) {
        l[k] = L;
        per[k] = true;
      }
      box.set(l, per);
      box_set = true;
    } else if (!box_set) {
      throw ParamError("density", "give 'density' (it sets the box) or a [box] section");
    }
  }

  std::int64_t count_;
  double mass_;
  double density_ = 0;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "random", modmd::Kind::Initializer, "1.0", "uniformly random positions; with density it sets a cubic box",
    {modmd::param_int("count", std::nullopt, "number of particles", 1, 1'000'000'000),
     modmd::optional_param(modmd::positive(
         modmd::param_float("density", std::nullopt, "1/length^D", "number density; sets a cubic periodic box"))),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass"))},
    modmd::factory2<RandomInit>(), modmd::factory3<RandomInit>()})
