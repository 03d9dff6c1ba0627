// Hertz-Mindlin contacts of frictional, rotating grains (README.md, docs/granular-friction.md):
// Hertz normal force (4/3) E* sqrt(R_eff delta) delta with the damping of Tsuji et al. (1992)
// from the restitution, a Mindlin tangential spring 8 G* sqrt(R_eff delta) in the contact's
// history, capped at Coulomb's mu |F_n|, and optional rolling resistance (Luding 2008), as LAMMPS
// pair granular hertz/material with damping tsuji and tangential mindlin.
#include "../common/frictional_pair.hpp"

MODMD_FRICTIONAL_PAIR_PLUGIN(modmd::friction::HertzMindlinLaw, modmd::friction::Turn::keep_length, "hertz-mindlin",
                             "Hertz-Mindlin contacts: Hertz normal force with Tsuji damping, Mindlin tangential "
                             "spring with Coulomb friction, rolling resistance; torques",
                             modmd::friction::material_params())
