// Forest-Ruth fourth-order integrator (Forest & Ruth 1990), position-first form:
//   x += t1 dt v; v += t2 dt a; x += t3 dt v; v += t4 dt a; x += t3 dt v; v += t2 dt a; x += t1 dt v
// with theta = 1 / (2 - 2^(1/3)), t1 = theta/2, t2 = theta, t3 = (1 - theta)/2, t4 = 1 - 2 theta.
// The same triple jump as yoshida4, but of position Verlet: the forces on entry are not used, so a
// step costs four force evaluations (three trial, one final).
#include <cmath>

#include "../common/splitting.hpp"

namespace {
using namespace modmd;

const double theta = 1.0 / (2.0 - std::cbrt(2.0));

template <int D>
class ForestRuth final : public splitting::Splitting<D, 4> {
 public:
  explicit ForestRuth(const Params& p)
      : splitting::Splitting<D, 4>(p.number("dt"),
                                   {0.5 * theta, 0.5 * (1.0 - theta), 0.5 * (1.0 - theta), 0.5 * theta},
                                   {0.0, theta, 1.0 - 2.0 * theta, theta, 0.0}) {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "forest-ruth", modmd::Kind::Integrator, "1.0",
    "Forest-Ruth 4th-order symplectic integrator (position form): four force evaluations per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<ForestRuth>(), modmd::factory3<ForestRuth>()})
