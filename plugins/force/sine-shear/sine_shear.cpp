// Sinusoidal shear field of the wet granular model (thesis ch. 3.2.3; docs/granular-observables.md):
//   F_axis(x) = f0 sin(2 pi x_gradient / L_gradient + phase)   on every particle,
// the other components zero. It has no potential: the energy contribution is 0 (also with
// per-particle energy), and no virial. Unwrapped positions are fine: sin has period L_gradient.
#include <algorithm>
#include <cmath>
#include <modmd/plugin.hpp>
#include <string>

namespace {
using namespace modmd;
constexpr double kTwoPi = 6.283185307179586476925;

int axis_index(const std::string& key, const std::string& name, int D) {
  if (name.size() == 1 && name[0] >= 'x' && name[0] < 'x' + D) return name[0] - 'x';
  throw ParamError(key, "'" + name + "' is not an axis of a " + std::to_string(D) + "D scene (x, y" +
                            (D == 3 ? ", z)" : ")"));
}

template <int D>
class SineShear final : public Force<D> {
 public:
  explicit SineShear(const Params& p)
      : f0_(p.number("f0")),
        phase_(p.number("phase")),
        axis_(axis_index("axis", p.has("axis") ? p.string("axis") : std::string(D == 3 ? "z" : "y"), D)),
        grad_(axis_index("gradient", p.string("gradient"), D)) {
    if (!std::isfinite(f0_)) throw ParamError("f0", "must be a finite number");
    if (!std::isfinite(phase_)) throw ParamError("phase", "must be a finite number");
    if (axis_ == grad_)
      throw ParamError("gradient", "the gradient axis must differ from the force axis (a shear, not a compression)");
  }
  void setup(const SetupContext<D>& ctx) override {
    if (!ctx.box.periodic(grad_))
      throw RunError(std::string("sine-shear: the gradient axis ") + char('x' + grad_) +
                     " must be periodic (the field has the box length as its period)");
  }
  void compute(const ForceContext<D>& ctx, const ForceRequest&, ForceResult&) override {
    auto& P = ctx.particles;
    const double k = kTwoPi / ctx.box.length(grad_);
    const double f0 = f0_, ph = phase_;
    const int a = axis_, g = grad_;
    Vec<D>* f = P.f.data();
    const Vec<D>* x = P.x.data();
    const std::size_t n = P.size();
    for (std::size_t i = 0; i < n; ++i) f[i][a] += f0 * std::sin(k * x[i][g] + ph);
    // no potential: nothing is added to the energy, the per-particle energy or the virial
  }

 private:
  double f0_, phase_;
  int axis_, grad_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "sine-shear", modmd::Kind::Force, "1.0",
    "sinusoidal shear field F_axis = f0 sin(2 pi x_gradient / L_gradient + phase); no potential (energy 0)",
    {modmd::param_float("f0", std::nullopt, "force", "amplitude of the shear force"),
     modmd::param_float("phase", 0.0, "rad", "phase of the sine"),
     modmd::optional_param(modmd::param_string("axis", std::nullopt,
                                               "direction of the force (default z in 3D, y in 2D)", {"x", "y", "z"})),
     modmd::param_string("gradient", "x", "axis along which the force varies (must be periodic)", {"x", "y", "z"})},
    modmd::factory2<SineShear>(), modmd::factory3<SineShear>()})
