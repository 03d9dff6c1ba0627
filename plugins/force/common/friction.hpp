#pragma once
// Frictional contacts of rotating grains (docs/granular-friction.md), shared by hertz-mindlin,
// linear-spring-dashpot (pair forces) and wall (a plane): a normal law (NormalLaw: elastic force,
// its energy, the normal and tangential stiffness and damping of a contact), and the tangential
// and rolling springs kept in the contact's history (Cundall & Strack 1979; Mindlin 1949;
// Luding 2008): a displacement turned into the current contact plane, advanced by the relative
// velocity times dt, with the force -k xi - eta u capped at the Coulomb limit mu |F_n|; when it
// slides, the spring is set to the length that gives the capped force (as LAMMPS does).
// Written once for double and for the pair layer's SIMD number (pair::real).
#include <array>
#include <cmath>
#include <modmd/pair.hpp>
#include <vector>

namespace modmd::friction {

template <int D>
inline constexpr int R = fields::rotational<D>;
template <class T, int D>
using Vector = std::array<T, D>;
template <class T, int D>
using Axial = std::array<T, R<D>>;  // angular quantities: 3 in 3D, the z component in 2D

template <class T, std::size_t N>
T dot(const std::array<T, N>& a, const std::array<T, N>& b) {
  T s = a[0] * b[0];
  for (std::size_t k = 1; k < N; ++k) s = s + a[k] * b[k];
  return s;
}
// w x a (w axial): the velocity of the point a of a body rotating with w.
template <class T, int D>
Vector<T, D> spin(const Axial<T, D>& w, const Vector<T, D>& a) {
  if constexpr (D == 3) return {w[1] * a[2] - w[2] * a[1], w[2] * a[0] - w[0] * a[2], w[0] * a[1] - w[1] * a[0]};
  else return {-w[0] * a[1], w[0] * a[0]};
}
// a x b, axial: the moment of the force b at the point a.
template <class T, int D>
Axial<T, D> moment(const Vector<T, D>& a, const Vector<T, D>& b) {
  if constexpr (D == 3) return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  else return {a[0] * b[1] - a[1] * b[0]};
}

// How a spring's displacement follows the turning contact plane.
enum class Turn {
  keep_length,       // projected into the plane and rescaled to its length, then advanced
                     // (Luding 2008 eq. 17; LAMMPS pair granular)
  project_advanced,  // advanced, then projected into the plane (LAMMPS gran/hooke/history)
};

// A spring-dashpot-slider in the contact plane: displacement xi, relative velocity u, stiffness
// k, damping eta, Coulomb limit Fmax.
template <class T, int D>
struct Slider {
  T k, eta, Fmax;

  // The force -k xi - eta u, capped at Fmax.
  Vector<T, D> force(const Vector<T, D>& xi, const Vector<T, D>& u) const {
    Vector<T, D> F;
    cap(F, xi, u);
    return F;
  }
  // F = the capped force; returns the mask of the springs that slide (|-k xi - eta u| > Fmax).
  auto cap(Vector<T, D>& F, const Vector<T, D>& xi, const Vector<T, D>& u) const {
    for (int a = 0; a < D; ++a) F[a] = -k * xi[a] - eta * u[a];
    const T fs2 = dot(F, F);
    const auto over = fs2 > Fmax * Fmax;
    const T s = pair::select(over, Fmax / pair::sqrt(pair::select(over, fs2, T(1.0))), T(1.0));
    for (int a = 0; a < D; ++a) F[a] = s * F[a];
    return over;
  }
  // One accepted step: xi into the plane normal to n and advanced by u h (h = dt; 0 at the
  // initial state), then the capped force; a sliding spring is set to the capped force's length.
  template <Turn how>
  Vector<T, D> advance(Vector<T, D>& xi, const Vector<T, D>& u, const Vector<T, D>& n, double h) const {
    if constexpr (how == Turn::keep_length) {
      turn(xi, n);
      for (int a = 0; a < D; ++a) xi[a] = xi[a] + u[a] * h;
    } else {
      for (int a = 0; a < D; ++a) xi[a] = xi[a] + u[a] * h;
      project(xi, n);
    }
    Vector<T, D> F;
    const auto slides = cap(F, xi, u);
    const T k_safe = pair::select(k > 0.0, k, T(1.0));
    for (int a = 0; a < D; ++a) xi[a] = pair::select(slides, -(F[a] + eta * u[a]) / k_safe, xi[a]);
    return F;
  }
  // xi projected into the plane normal to n and rescaled to its length, when it left the plane by
  // more than round-off (relative to the Coulomb limit, as LAMMPS).
  void turn(Vector<T, D>& xi, const Vector<T, D>& n) const {
    const T xn = dot(xi, n), before = dot(xi, xi);
    const auto off = pair::abs(xn) * k > 1e-10 * Fmax;
    Vector<T, D> p;
    for (int a = 0; a < D; ++a) p[a] = xi[a] - xn * n[a];
    const T after = dot(p, p);
    const T s = pair::select(after > 0.0, pair::sqrt(before) / pair::sqrt(pair::select(after > 0.0, after, T(1.0))), T(0.0));
    for (int a = 0; a < D; ++a) xi[a] = pair::select(off, s * p[a], xi[a]);
  }
  static void project(Vector<T, D>& xi, const Vector<T, D>& n) {
    const T xn = dot(xi, n);
    for (int a = 0; a < D; ++a) xi[a] = xi[a] - xn * n[a];
  }
  T energy(const Vector<T, D>& xi) const { return 0.5 * k * dot(xi, xi); }
};

// What a normal law gives for one contact.
template <class T>
struct Normal {
  T elastic;     // elastic normal force (> 0 repulsive)
  T energy;      // its potential energy
  T eta_n;       // normal damping: F_d = -eta_n v_n
  T kt, eta_t;   // tangential spring stiffness and damping
  T lever_i, lever_j;  // distances from the centres to the contact point for the torques
};

// One contact: geometry and velocities of i against j (j may be a wall: no radius, no mass).
template <class T, int D>
struct Contact {
  T r, delta;            // distance of the centres (to the wall), overlap
  Vector<T, D> n;        // unit normal from j to i
  T R_eff, m_eff;        // effective radius and mass
  T Ri, Rj;              // radii (Rj = 0 for a wall) for the contact velocity
  Vector<T, D> dv;       // v_i - v_j
  Axial<T, D> wi, wj;    // angular velocities (wj = 0 for a wall)
  T vn;                  // dv . n
  // The relative velocity of the surfaces at the contact, tangential part:
  // dv_t + n x (R_i w_i + R_j w_j).
  Vector<T, D> tangential_velocity() const {
    Axial<T, D> w;
    for (int a = 0; a < R<D>; ++a) w[a] = Ri * wi[a] + Rj * wj[a];
    const Vector<T, D> s = spin<T, D>(w, n);
    Vector<T, D> u;
    for (int a = 0; a < D; ++a) u[a] = dv[a] - vn * n[a] - s[a];
    return u;
  }
  // The rolling velocity R_eff (w_i - w_j) x n (Luding 2008; LAMMPS rolling sds).
  Vector<T, D> rolling_velocity() const {
    Axial<T, D> w;
    for (int a = 0; a < R<D>; ++a) w[a] = R_eff * (wi[a] - wj[a]);
    return spin<T, D>(w, n);
  }
};

// The forces and torques of a contact and the spring state after them. Law: the normal law
// (normal(contact) -> Normal<T>), mu / mu_r: sliding and rolling friction coefficients.
template <class T, int D>
struct Response {
  T normal;                 // normal force (> 0 repulsive), elastic + damping
  Vector<T, D> tangential;  // tangential force on i
  Vector<T, D> rolling;     // rolling resistance "force" (the torque R_eff n x F_r on i)
  Axial<T, D> torque_i, torque_j;
  T elastic_energy;         // normal elastic energy (the springs' energies are the caller's)
  T springs_energy;         // 1/2 k_t |xi|^2 + 1/2 k_r |rho|^2
  // The power of everything but the normal elastic force on the pair: the rate at which they
  // take kinetic energy (damping, friction, the springs' forces).
  T power(const Contact<T, D>& c) const {
    T P = normal_damping * c.vn;
    for (int a = 0; a < D; ++a) P = P + tangential[a] * c.dv[a];
    for (int a = 0; a < R<D>; ++a) P = P + torque_i[a] * c.wi[a] + torque_j[a] * c.wj[a];
    return P;
  }
  T normal_damping;  // -eta_n v_n
};

// The contact's forces from its springs xi (tangential) and rho (rolling). advance: an accepted
// step (the springs turn and advance by h and are capped, as Slider::advance), else the
// springs as they are. rolling: 1 with rolling resistance, 0 without (the rolling spring then
// has no stiffness and no damping: it exerts nothing and stores nothing).
template <Turn how, int D, class T>
Response<T, D> respond(const Contact<T, D>& c, const Normal<T>& law, double mu, double mu_r, double rolling,
                       Vector<T, D>& xi, Vector<T, D>& rho, bool advance, double h) {
  Response<T, D> out;
  out.normal_damping = -law.eta_n * c.vn;
  out.normal = law.elastic + out.normal_damping;
  out.elastic_energy = law.energy;
  const T Fn = pair::abs(out.normal);
  const Slider<T, D> t{law.kt, law.eta_t, mu * Fn};
  const Vector<T, D> u = c.tangential_velocity();
  out.tangential = advance ? t.template advance<how>(xi, u, c.n, h) : t.force(xi, u);
  out.springs_energy = t.energy(xi);
  Vector<T, D> arm_i, arm_j;
  for (int a = 0; a < D; ++a) arm_i[a] = -law.lever_i * c.n[a], arm_j[a] = law.lever_j * c.n[a];
  Vector<T, D> minus_ft;
  for (int a = 0; a < D; ++a) minus_ft[a] = -out.tangential[a];
  out.torque_i = moment<T, D>(arm_i, out.tangential);
  out.torque_j = moment<T, D>(arm_j, minus_ft);
  const Slider<T, D> r{rolling * law.kt, rolling * law.eta_t, mu_r * Fn};
  const Vector<T, D> ur = c.rolling_velocity();
  out.rolling = advance ? r.template advance<how>(rho, ur, c.n, h) : r.force(rho, ur);
  out.springs_energy = out.springs_energy + r.energy(rho);
  const Axial<T, D> tr = moment<T, D>(c.n, out.rolling);
  for (int a = 0; a < R<D>; ++a) {
    out.torque_i[a] = out.torque_i[a] + c.R_eff * tr[a];
    out.torque_j[a] = out.torque_j[a] - c.R_eff * tr[a];
  }
  return out;
}

// The coefficient of Tsuji, Tanaka & Ishida (1992) that gives a Hertz contact with damping
// eta_n = alpha sqrt(m_eff k_n), k_n = (4/3) E* sqrt(R_eff delta), the normal restitution e
// (the polynomial fit LAMMPS pair granular uses for `damping tsuji`).
inline double tsuji_alpha(double e) {
  const double c[] = {1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218};
  double a = 0, p = 1;
  for (double ck : c) {
    a += ck * p;
    p *= e;
  }
  return a;
}

// Hertz-Mindlin for two grains of one material (Young's modulus E, Poisson ratio nu):
// E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu) (1 + nu)), a = sqrt(R_eff delta),
// F_n = (4/3) E* a delta, U = (2/5) F_n delta, k_t = 8 G* a, eta_n = eta_t = alpha(e) sqrt(m_eff k_n);
// torques act at R - delta/2 from the centres (LAMMPS pair granular).
struct HertzMindlinLaw {
  double E_star = 0, G_star = 0, alpha = 0;
  // The keys youngs_modulus, poisson_ratio, restitution, checked.
  static HertzMindlinLaw from(const Params& p) {
    const double E = p.number("youngs_modulus"), nu = p.number("poisson_ratio"), e = p.number("restitution");
    if (!(nu > -1.0)) throw ParamError("poisson_ratio", "must be > -1");
    if (!(e > 0.0)) throw ParamError("restitution", "must be > 0");
    return {E / (2.0 * (1.0 - nu * nu)), E / (4.0 * (2.0 - nu) * (1.0 + nu)), tsuji_alpha(e)};
  }
  template <class T, int D>
  Normal<T> normal(const Contact<T, D>& c) const {
    const T delta = pair::max(c.delta, T(0.0));
    const T a = pair::sqrt(c.R_eff * delta);
    const T kn = (4.0 / 3.0 * E_star) * a;
    Normal<T> out;
    out.elastic = kn * delta;
    out.energy = 0.4 * out.elastic * delta;
    out.eta_n = alpha * pair::sqrt(c.m_eff * kn);
    out.kt = (8.0 * G_star) * a;
    out.eta_t = out.eta_n;
    out.lever_i = c.Ri - 0.5 * delta;
    out.lever_j = pair::max(c.Rj - 0.5 * delta, T(0.0));
    return out;
  }
};

// Cundall-Strack linear spring-dashpot (LAMMPS gran/hooke/history): F_n = k_n delta,
// U = k_n delta^2 / 2, eta_n = m_eff gamma_n, k_t, eta_t = m_eff gamma_t; torques at R from the
// centres.
struct LinearSpringDashpotLaw {
  double kn = 0, kt = 0, gamma_n = 0, gamma_t = 0;
  static LinearSpringDashpotLaw from(const Params& p) {
    return {p.number("kn"), p.number("kt"), p.number("gamma_n"), p.number("gamma_t")};
  }
  template <class T, int D>
  Normal<T> normal(const Contact<T, D>& c) const {
    const T delta = pair::max(c.delta, T(0.0));
    Normal<T> out;
    out.elastic = kn * delta;
    out.energy = 0.5 * kn * delta * delta;
    out.eta_n = gamma_n * c.m_eff;
    out.kt = T(kt);
    out.eta_t = gamma_t * c.m_eff;
    out.lever_i = c.Ri;
    out.lever_j = c.Rj;
    return out;
  }
};

// The keys every frictional contact has (ranges in the schema).
inline std::vector<ParamSpec> material_params() {
  return {positive(param_float("youngs_modulus", std::nullopt, "energy/length^3", "Young's modulus E of the grains")),
          param_float("poisson_ratio", 0.3, "", "Poisson ratio nu of the grains", -1.0, 0.5),
          param_float("restitution", 0.9, "",
                      "normal coefficient of restitution e (0, 1]: the damping eta_n = alpha(e) sqrt(m_eff k_n) "
                      "of Tsuji et al. 1992",
                      0.0, 1.0)};
}
inline std::vector<ParamSpec> friction_params() {
  return {param_float("friction", 0.5, "", "Coulomb sliding friction coefficient mu", 0.0),
          param_float("rolling_friction", 0.0, "",
                      "rolling friction coefficient mu_r (0: no rolling resistance); the rolling spring has k_t and "
                      "eta_t",
                      0.0)};
}
inline std::vector<ParamSpec> joined(std::vector<ParamSpec> a, const std::vector<ParamSpec>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

}  // namespace modmd::friction
