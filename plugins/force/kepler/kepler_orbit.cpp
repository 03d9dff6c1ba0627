// kepler-orbit: places `count` test particles on one Kepler ellipse around `center` (in the
// x-y plane, perihelion on +x), particle k at mean anomaly 2 pi k / count, with the exact orbital
// velocity for the gravitational parameter `gm` (use the same gm as the kepler force).
#include <modmd/plugin.hpp>

#include <cmath>
#include <numbers>

namespace {
using namespace modmd;

template <int D>
class KeplerOrbit final : public Initializer<D> {
 public:
  explicit KeplerOrbit(const Params& p)
      : n_(static_cast<std::size_t>(p.integer("count"))),
        gm_(p.number("gm")),
        a_(p.number("semi_major_axis")),
        e_(p.number("eccentricity")),
        m_(p.number("mass")) {
    if (p.has("center")) {
      const auto c = p.numbers("center");
      for (int k = 0; k < D; ++k) c_[k] = c[k];
      given_ = true;
    }
  }
  void apply(InitContext<D>& ctx) override {
    if (!given_)
      for (int k = 0; k < D; ++k) c_[k] = 0.5 * ctx.box.length(k);
    const double b = a_ * std::sqrt(1.0 - e_ * e_);
    const double nmot = std::sqrt(gm_ / (a_ * a_ * a_));
    for (std::size_t j = 0; j < n_; ++j) {
      const double M = 2.0 * std::numbers::pi * static_cast<double>(j) / static_cast<double>(n_);
      double E = M;
      for (int it = 0; it < 50; ++it) E -= (E - e_ * std::sin(E) - M) / (1.0 - e_ * std::cos(E));
      const double den = 1.0 - e_ * std::cos(E);
      Vec<D> x = c_, v{};
      x[0] += a_ * (std::cos(E) - e_);
      x[1] += b * std::sin(E);
      v[0] = -a_ * nmot * std::sin(E) / den;
      v[1] = b * nmot * std::cos(E) / den;
      ctx.particles.add(x, v, 1.0 / m_);
    }
  }

 private:
  std::size_t n_;
  double gm_, a_, e_, m_;
  Vec<D> c_{};
  bool given_ = false;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "kepler-orbit", modmd::Kind::Initializer, "1.0",
    "test particles on one Kepler ellipse (x-y plane), equally spaced in mean anomaly",
    {modmd::param_int("count", 1, "number of particles", 1),
     modmd::positive(modmd::param_float("gm", 1.0, "length^3/time^2", "gravitational parameter (as in the kepler force)")),
     modmd::positive(modmd::param_float("semi_major_axis", 1.0, "length", "semi-major axis a")),
     modmd::param_float("eccentricity", 0.5, "", "eccentricity e, 0 <= e < 1", 0.0, 0.999999),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass")),
     modmd::optional_param(modmd::param_floats("center", std::nullopt, "length", "focus (default: the box centre)", -1))},
    modmd::factory2<KeplerOrbit>(), modmd::factory3<KeplerOrbit>()})
