// Radii (and masses) for particles that already exist (after lattice, random or from-file):
// polydispersity for the wet granular model (docs/granular-observables.md). The radius distributions are
// shared with the packers (../common/radii.hpp); this initializer draws from its own stream.
#include <modmd/plugin.hpp>

#include "../common/radii.hpp"

namespace {
using namespace modmd;

template <int D>
class Radii final : public Initializer<D> {
 public:
  explicit Radii(const Params& p)
      : dist_(packing::RadiusDistribution::from(p, p.number("mean_radius"))),
        masses_(p.string("mass")),
        normalize_(p.boolean("normalize")) {}
  Requirements requirements() const override {
    Requirements r;
    r.provides = {fields::radius};
    return r;
  }
  void apply(InitContext<D>& ctx) override {
    auto& P = ctx.particles;
    require_particles(P.size());
    std::vector<double> R = dist_.draw(P.size(), ctx.rng);
    if (normalize_) packing::RadiusDistribution::normalize(R, dist_.mean);
    auto& rad = P.field(fields::radius);
    for (std::size_t i = 0; i < P.size(); ++i) rad[i] = R[i];
    if (masses_ == "keep") return;
    packing::MassRule rule{masses_ == "volume", 1.0, dist_.mean};
    for (std::size_t i = 0; i < P.size(); ++i) P.inv_mass[i] = 1.0 / rule.template mass<D>(R[i]);
  }
  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override {
    require_particles(ctx.particles);
    return 0;
  }

 private:
  static void require_particles(std::size_t n) {
    if (n == 0) throw RunError("radii: no particles yet; put it after the initializer that creates them");
  }
  packing::RadiusDistribution dist_;
  std::string masses_;
  bool normalize_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "radii", modmd::Kind::Initializer, "1.0",
    "assigns radii (monodisperse, uniform, gaussian, bidisperse) and masses to existing particles",
    modmd::packing::with_distribution_params(
        {modmd::positive(modmd::param_float("mean_radius", 1.0, "length", "number-mean radius of the distribution")),
         modmd::param_string("mass", "unit",
                             "unit: m = 1; volume: m = (R / mean_radius)^D; keep: leave the masses set earlier",
                             {"unit", "volume", "keep"}),
         modmd::param_bool("normalize", false,
                           "rescale the drawn radii so that their sample mean is exactly mean_radius")},
        true),
    modmd::factory2<Radii>(), modmd::factory3<Radii>()})
