// Hertz-Mindlin contacts of frictional, rotating grains (README.md, docs/granular-friction.md):
// Hertz normal force (4/3) E* sqrt(R_eff delta) delta with the damping of Tsuji et al. (1992)
// from the restitution, a Mindlin tangential spring 8 G* sqrt(R_eff delta) in the contact's
// history, capped at Coulomb's mu |F_n|, and optional rolling resistance (Luding 2008), as LAMMPS
// pair granular hertz/material with damping tsuji and tangential mindlin.
#include "../common/frictional_pair.hpp"

namespace {
using namespace modmd;
using ContactFactory = friction::FrictionalPairFactory<friction::HertzMindlinLaw, friction::Turn::keep_length>;
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "hertz-mindlin", modmd::Kind::Force, "1.0",
    "Hertz-Mindlin contacts: Hertz normal force with Tsuji damping, Mindlin tangential spring with Coulomb "
    "friction, rolling resistance; torques",
    modmd::friction::joined(modmd::friction::material_params(), modmd::friction::friction_params()),
    &ContactFactory::make<2>, &ContactFactory::make<3>})
