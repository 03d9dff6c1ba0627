#pragma once
// The pair evaluator of frictional grains (hertz-mindlin, linear-spring-dashpot): a bonded
// evaluator of the pair layer whose bonds are the contacts (overlap > 0) and whose history is
// the tangential spring (D values), the rolling spring (D values; without rolling friction its
// stiffness and damping are zero, so that it exerts nothing), the springs' energy and the energy
// the contact dissipated in the last accepted step.
//
// At an accepted state (bond(): once per step, velocities v(t + dt/2) of velocity Verlet) the
// springs turn into the contact plane and advance by the relative velocity times dt (not at
// step 0: the initial state, as LAMMPS' setup), capped at the Coulomb limits. The dissipated
// energy of the step is -dt P - (U_s(t + dt) - U_s(t)), P the power of the damping, friction and
// spring forces and torques on the pair (Response::power), U_s the springs' energy; with the
// normal elastic energy (the pair energy) the books K + K_rot + U + dissipated close to first
// order in dt. Forces (operator(), also at trial states) come from the springs as stored.
// Law: the normal law (friction.hpp) and its keys, constructed from the Params.
#include <algorithm>

#include "friction.hpp"

namespace modmd::friction {

template <int D, class Law, Turn how>
class FrictionalPair {
 public:
  static constexpr bool bonded = true;
  static constexpr bool noncentral = true;
  static constexpr unsigned inputs = pair::radius | pair::velocity | pair::mass | pair::angular_velocity;
  static constexpr const char* extra_field = fields::torque;
  static constexpr int extra_field_components = R<D>;
  static constexpr int extras = R<D> + 1;  // the torque, then half the pair's dissipation
  static constexpr std::array<const char*, 2> provides = {fields::angular_velocity, fields::torque};
  static constexpr int springs = 2 * D;
  static constexpr int energy_slot = springs, dissipated_slot = springs + 1;
  static constexpr int history = springs + 2;

  explicit FrictionalPair(const Params& p)
      : law_(Law::from(p)), mu_(p.number("friction")), mu_r_(p.number("rolling_friction")),
        rolling_(mu_r_ > 0 ? 1.0 : 0.0) {}

  template <int Dim>
  void setup(const SetupContext<Dim>& ctx) {
    double rmax = 0;
    for (double R : ctx.particles.field(fields::radius)) rmax = std::max(rmax, R);
    cutoff_ = 2.0 * rmax;
    dt_ = ctx.dt;
  }
  double cutoff() const { return cutoff_; }
  double rupture(double Ri, double Rj) const { return Ri + Rj; }
  template <int Dim>
  void begin_pass(const ForceContext<Dim>& ctx) {
    step_dt_ = ctx.step == 0 ? 0.0 : dt_;
  }

  template <class P>
  auto touching(const P& p) const {
    const auto S = p.radius_i + p.radius_j;
    return p.r2 < S * S;
  }
  // Touching pairs, and at the accepted state where a contact opened the pair once more: its
  // springs' energy is dissipated there.
  template <class P>
  auto interacts(const P& p) const {
    return touching(p) | p.bonded;
  }
  // An accepted state: the contact's springs advance, its books for the step. A contact that
  // opened keeps its bond for this step (springs zero, no force) and is dropped at the next.
  template <class P>
  auto bond(P& p) const {
    using T = typename P::number;
    const auto touch = touching(p);
    const Contact<T, D> c = contact(p);
    Vector<T, D> xi, rho;
    load(p, xi, rho);
    auto r = respond<how, D>(c, law_.normal(c), mu_, mu_r_, rolling_, xi, rho, true, step_dt_);
    only_touching(r, touch);
    for (int a = 0; a < D; ++a) {
      xi[a] = pair::select(touch, xi[a], T(0.0));
      rho[a] = pair::select(touch, rho[a], T(0.0));
    }
    store(p, xi, rho);
    const T U0 = p.history[energy_slot];
    p.history[energy_slot] = r.springs_energy;
    p.history[dissipated_slot] = -step_dt_ * r.power(c) - (r.springs_energy - U0);
    return touch | (p.bonded & (U0 != 0.0));
  }
  template <class P>
  void operator()(P& p) const {
    using T = typename P::number;
    const Contact<T, D> c = contact(p);
    Vector<T, D> xi, rho;
    load(p, xi, rho);
    auto r = respond<how, D>(c, law_.normal(c), mu_, mu_r_, rolling_, xi, rho, false, 0.0);
    only_touching(r, touching(p));
    p.force = r.normal / c.r;
    p.fv = r.tangential;
    p.energy = r.elastic_energy + r.springs_energy;
    for (int a = 0; a < R<D>; ++a) {
      p.extra_i[a] = r.torque_i[a];
      p.extra_j[a] = r.torque_j[a];
    }
    p.extra_i[R<D>] = p.extra_j[R<D>] = 0.5 * p.history[dissipated_slot];
  }
  bool extras_wanted(bool) const { return true; }  // torques at every evaluation
  template <int Dim>
  void accepted(const pair::Accepted<Dim>& a) const {
    if (!a.extras) return;
    double* diss = a.particles.field("dissipated_energy").data();
    for (std::size_t i = 0; i < a.particles.size(); ++i) diss[i] += a.extras[i];
  }

 private:
  // No force, torque or energy where the grains do not touch.
  template <class T, class M>
  static void only_touching(Response<T, D>& r, const M& touch) {
    const T zero(0.0);
    r.normal = pair::select(touch, r.normal, zero);
    r.normal_damping = pair::select(touch, r.normal_damping, zero);
    r.elastic_energy = pair::select(touch, r.elastic_energy, zero);
    r.springs_energy = pair::select(touch, r.springs_energy, zero);
    for (int a = 0; a < D; ++a) {
      r.tangential[a] = pair::select(touch, r.tangential[a], zero);
      r.rolling[a] = pair::select(touch, r.rolling[a], zero);
    }
    for (int a = 0; a < R<D>; ++a) {
      r.torque_i[a] = pair::select(touch, r.torque_i[a], zero);
      r.torque_j[a] = pair::select(touch, r.torque_j[a], zero);
    }
  }
  template <class P>
  static Contact<typename P::number, D> contact(const P& p) {
    using T = typename P::number;
    Contact<T, D> c;
    c.r = pair::sqrt(p.r2);
    const T inv_r = 1.0 / c.r;
    c.delta = p.radius_i + p.radius_j - c.r;
    for (int a = 0; a < D; ++a) c.n[a] = p.d[a] * inv_r;
    c.Ri = p.radius_i;
    c.Rj = p.radius_j;
    c.R_eff = p.radius_i * p.radius_j / (p.radius_i + p.radius_j);
    c.m_eff = 1.0 / (p.inv_mass_i + p.inv_mass_j);
    c.dv = p.dv;
    c.wi = p.w_i;
    c.wj = p.w_j;
    c.vn = dot(c.dv, c.n);
    return c;
  }
  template <class P, class T>
  static void load(const P& p, Vector<T, D>& xi, Vector<T, D>& rho) {
    for (int a = 0; a < D; ++a) xi[a] = p.history[a], rho[a] = p.history[D + a];
  }
  template <class P, class T>
  static void store(P& p, const Vector<T, D>& xi, const Vector<T, D>& rho) {
    for (int a = 0; a < D; ++a) p.history[a] = xi[a], p.history[D + a] = rho[a];
  }

  Law law_;
  double mu_, mu_r_;
  double rolling_;  // 1 with rolling friction, else 0 (scales the rolling spring)
  double cutoff_ = 0, dt_ = 0, step_dt_ = 0;
};

template <class Law, Turn how>
struct FrictionalPairFactory {
  template <int D>
  static Component* make(const Params& p) {
    return new pair::PairForce<D, FrictionalPair<D, Law, how>>(p);
  }
};

}  // namespace modmd::friction

// The whole plugin of a frictional pair contact: its normal law, how its springs turn, its name
// and description, and the keys of its law (the friction keys are added).
#define MODMD_FRICTIONAL_PAIR_PLUGIN(Law, how, name, description, ...)                                    \
  MODMD_PLUGIN(::modmd::PluginManifest{                                                                   \
      name, ::modmd::Kind::Force, "1.0", description,                                                     \
      ::modmd::friction::joined(__VA_ARGS__, ::modmd::friction::friction_params()),                        \
      &::modmd::friction::FrictionalPairFactory<Law, how>::make<2>,                                        \
      &::modmd::friction::FrictionalPairFactory<Law, how>::make<3>})
