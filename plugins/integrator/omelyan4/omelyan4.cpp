// Omelyan, Mryglod & Folk (2002) optimised fourth-order integrator, velocity form of their
// "PEFRL" scheme (eq. 33 of Comput. Phys. Commun. 146, 188):
//   v += xi dt a; x += (1 - 2 lambda) dt/2 v; v += chi dt a; x += lambda dt v;
//   v += (1 - 2 (chi + xi)) dt a; x += lambda dt v; v += chi dt a; x += (1 - 2 lambda) dt/2 v;
//   v += xi dt a
// xi = 0.1786178958448091, lambda = -0.2123418310626054, chi = -0.06626458266981849.
// Fourth order, symplectic, time reversible, four force evaluations per step (three trial, one
// final); its leading error constant is about 1/100 of Forest-Ruth's.
#include "../common/splitting.hpp"

namespace {
using namespace modmd;

constexpr double xi = 0.1786178958448091;
constexpr double lambda = -0.2123418310626054;
constexpr double chi = -0.06626458266981849;

template <int D>
class Omelyan4 final : public splitting::Splitting<D, 4> {
 public:
  explicit Omelyan4(const Params& p)
      : splitting::Splitting<D, 4>(p.number("dt"),
                                   {0.5 * (1.0 - 2.0 * lambda), lambda, lambda, 0.5 * (1.0 - 2.0 * lambda)},
                                   {xi, chi, 1.0 - 2.0 * (chi + xi), chi, xi}) {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "omelyan4", modmd::Kind::Integrator, "1.0",
    "Omelyan-Mryglod-Folk optimised 4th-order symplectic integrator (PEFRL, velocity form): four force "
    "evaluations per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<Omelyan4>(), modmd::factory3<Omelyan4>()})
