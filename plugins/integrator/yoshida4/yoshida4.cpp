// Yoshida's fourth-order triple jump of velocity Verlet (Yoshida 1990):
//   VV(w1 dt) VV(w0 dt) VV(w1 dt),  w1 = 1 / (2 - 2^(1/3)),  w0 = -2^(1/3) / (2 - 2^(1/3)).
// Fourth order, symplectic, time reversible; the merged kicks leave three force evaluations per
// step (two trial, one final).
#include <cmath>

#include "../common/splitting.hpp"

namespace {
using namespace modmd;

const double cbrt2 = std::cbrt(2.0);
const double w1 = 1.0 / (2.0 - cbrt2);
const double w0 = -cbrt2 / (2.0 - cbrt2);

template <int D>
class Yoshida4 final : public splitting::Splitting<D, 3> {
 public:
  explicit Yoshida4(const Params& p)
      : splitting::Splitting<D, 3>(p.number("dt"), {w1, w0, w1},
                                   {0.5 * w1, 0.5 * (w1 + w0), 0.5 * (w0 + w1), 0.5 * w1}) {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "yoshida4", modmd::Kind::Integrator, "1.0",
    "Yoshida's 4th-order triple jump of velocity Verlet: symplectic, three force evaluations per step",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time", "time step"))},
    modmd::factory2<Yoshida4>(), modmd::factory3<Yoshida4>()})
