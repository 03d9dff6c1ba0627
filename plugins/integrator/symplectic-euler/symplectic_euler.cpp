// Symplectic Euler (kick then drift): v += f(x) dt / m; x += v dt. First order, symplectic,
// not time reversible; one force evaluation per step.
#include "../common/splitting.hpp"

namespace {
using namespace modmd;

template <int D>
class SymplecticEuler final : public splitting::Splitting<D, 1> {
 public:
  explicit SymplecticEuler(const Params& p) : splitting::Splitting<D, 1>(p.number("dt"), {1.0}, {1.0, 0.0}) {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "symplectic-euler", modmd::Kind::Integrator, "1.0",
    "symplectic Euler (kick, then drift): first order, symplectic, one force evaluation per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<SymplecticEuler>(), modmd::factory3<SymplecticEuler>()})
