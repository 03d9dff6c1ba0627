// Leapfrog in position-Verlet form (drift-kick-drift):
//   x += v dt/2;  v += f(x) dt / m;  x += v dt/2.
// Second order, symplectic, time reversible. The force at the half-step positions is a trial
// evaluation; the core's contract (forces at the new positions on exit) adds the final one, so a
// step costs two force evaluations.
#include "../common/splitting.hpp"

namespace {
using namespace modmd;

template <int D>
class Leapfrog final : public splitting::Splitting<D, 2> {
 public:
  explicit Leapfrog(const Params& p) : splitting::Splitting<D, 2>(p.number("dt"), {0.5, 0.5}, {0.0, 1.0, 0.0}) {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "leapfrog", modmd::Kind::Integrator, "1.0",
    "leapfrog / position Verlet (drift-kick-drift): second order, symplectic, two force evaluations per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<Leapfrog>(), modmd::factory3<Leapfrog>()})
