#pragma once
// What an evaluator sees of a pair and what it may declare (modmd/pair.hpp has the contract).
#include <array>
#include <cstdint>

#include "modmd/pair/simd.hpp"
#include "modmd/particles.hpp"
#include "modmd/vec.hpp"

namespace modmd::pair {

// What an evaluator reads besides the displacement (Evaluator::inputs, a sum of these).
enum Input : unsigned {
  radius = 1u,    // radius_i, radius_j: the "radius" field, or Evaluator::radius() for all
  velocity = 2u,  // dv = v_i - v_j
  mass = 4u,      // inv_mass_i, inv_mass_j
  angular_velocity = 8u,  // w_i, w_j: the "angular_velocity" field (fields::rotational<D> each)
};

// One pair (T = double) or one pair per lane (T = real). K coefficients per species pair, X
// extra per-particle outputs, H history values per bond, V = D for a non-central force.
template <class T, int D, int K = 0, int X = 0, int H = 0, int V = 0>
struct Pair {
  using number = T;
  using mask_type = mask_of<T>;
  // ---- what the layer fills in (only what Evaluator::inputs and its declarations ask for: the
  // rest is left unset, so that a pair costs no stores it does not need)
  T r2;                        // |x_i - x_j|^2, nearest image
  std::array<T, D> d;          // x_i - x_j, nearest image
  T radius_i, radius_j;        // Input radius
  std::array<T, D> dv;         // v_i - v_j (Input velocity)
  T inv_mass_i, inv_mass_j;    // Input mass
  std::array<T, fields::rotational<D>> w_i, w_j;  // Input angular_velocity
  std::array<T, K> c;          // the coefficients of the pair's species (Evaluator::coefficients)
  mask_type bonded;            // bonded evaluators: the pair's bond (after bond() at accepted states)
  std::array<T, H> history;    // bonded evaluators: the bond's values; bond() may change them
  // ---- what the evaluator computes: force and energy start at zero; an evaluator that declares
  // extras or is non-central sets those on every call
  T force{};                           // |F| / r: the force on i is force * d (> 0: repulsive)
  std::array<T, V> fv;                 // non-central evaluators: more force on i (-fv on j)
  T energy{};                          // U of the pair (read only when energy is asked for)
  std::array<T, X> extra_i, extra_j;  // Evaluator::extras: added to particle i and to j
};

// A bond that formed or broke, as the evaluator's event() sees it (at an accepted state).
template <int D>
struct Event {
  std::uint32_t i, j;   // particle indices
  bool formed;          // true: formed; false: broke (or fell out of the list)
  Vec<D> d;             // x_i - x_j, nearest image
  double r;             // |d|
  double radius_i, radius_j;
  Vec<D> dv;            // v_i - v_j
  double dt;            // the time step
};

// ---- the evaluator's declarations, with their defaults -----------------------------------
template <class E>
consteval unsigned inputs_of() {
  if constexpr (requires { E::inputs; }) return E::inputs;
  else return 0u;
}
template <class E>
consteval int coefficients_of() {
  if constexpr (requires { E::coefficients; }) return E::coefficients;
  else return 0;
}
template <class E>
consteval int extras_of() {
  if constexpr (requires { E::extras; }) return E::extras;
  else return 0;
}
template <class E>
consteval int history_of() {
  if constexpr (requires { E::history; }) return E::history;
  else return 0;
}
template <class E>
consteval bool bonded_of() {
  if constexpr (requires { E::bonded; }) return E::bonded;
  else return false;
}
template <class E>
consteval bool noncentral_of() {
  if constexpr (requires { E::noncentral; }) return E::noncentral;
  else return false;
}

// How many of the extras go into Evaluator::extra_field (the rest into the layer's buffer).
template <class E>
consteval int field_extras_of() {
  if constexpr (requires { E::extra_field_components; }) return E::extra_field_components;
  else if constexpr (requires { E::extra_field; }) return extras_of<E>();
  else return 0;
}

template <class T, int D, class E>
using PairOf = Pair<T, D, coefficients_of<E>(), extras_of<E>(), history_of<E>(), noncentral_of<E>() ? D : 0>;

}  // namespace modmd::pair
