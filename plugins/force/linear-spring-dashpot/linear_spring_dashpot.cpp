// Linear spring-dashpot contacts of frictional, rotating grains (Cundall & Strack 1979; README.md,
// docs/granular-friction.md): F_n = k_n delta - m_eff gamma_n v_n, a tangential spring k_t with
// damping m_eff gamma_t in the contact's history, capped at Coulomb's mu |F_n|, optional rolling
// resistance (Luding 2008); the model of LAMMPS gran/hooke/history.
#include "../common/frictional_pair.hpp"

MODMD_FRICTIONAL_PAIR_PLUGIN(
    modmd::friction::LinearSpringDashpotLaw, modmd::friction::Turn::project_advanced, "linear-spring-dashpot",
    "Cundall-Strack linear spring-dashpot contacts with a tangential spring and Coulomb friction, rolling "
    "resistance; torques",
    std::vector<modmd::ParamSpec>{
        modmd::positive(modmd::param_float("kn", std::nullopt, "force/length", "normal spring constant k_n")),
        modmd::positive(modmd::param_float("kt", std::nullopt, "force/length", "tangential spring constant k_t")),
        modmd::param_float("gamma_n", 0.0, "1/time", "normal damping: F_d = -m_eff gamma_n v_n", 0.0),
        modmd::param_float("gamma_t", 0.0, "1/time", "tangential damping: -m_eff gamma_t v_t", 0.0)})
