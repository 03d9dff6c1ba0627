// Failure diagnostics after every step: non-finite positions, velocities or forces and the
// divergence guard's bounds (guard.hpp) stop the run with the last good state written and the
// component at fault named.
#include <cmath>

#include "simulation_state.hpp"

namespace modmd {
namespace {

// One pass over x, v and f (one parallel region): whether all are finite, and the sum of v^2
// for the guard's temperature.
struct Scan {
  bool finite;
  double sum_v2;
};
template <int D>
Scan scan(const std::vector<Vec<D>>& x, const std::vector<Vec<D>>& v, const std::vector<Vec<D>>& f) {
  double s = 0, v2 = 0;
  const std::size_t n = x.size();
  if (n == 0) return {true, 0.0};
  // (each term of s is 0 or NaN, so the sum is 0 or NaN in any order: `simd` may reorder it,
  // and the loop runs on vectors instead of one chain of dependent additions; v2 is compared
  // with a bound only, so its order does not matter either)
  const double *a = x.data()->data(), *b = v.data()->data(), *c = f.data()->data();
  const std::size_t m = n * D;
#pragma omp parallel for simd schedule(static) reduction(+ : s, v2) if (n >= parallel_min)
  for (std::size_t i = 0; i < m; ++i) {
    s += a[i] * 0.0 + b[i] * 0.0 + c[i] * 0.0;  // NaN or inf anywhere: s NaN
    v2 += b[i] * b[i];
  }
  return {s == 0.0, v2};
}

// One force alone at the current positions, adding into p.f.
template <int D, class Entry>
ForceResult compute_alone(Entry& f, ForceContext<D> ctx, const ForceRequest& req) {
  ForceResult r;
  f.obj->compute(ctx, req, r);
  return r;
}

}  // namespace

template <int D>
void Simulation<D>::State::check_state(std::uint64_t s) {
  const Scan sc = scan<D>(p.x, p.v, p.f);
  if (!sc.finite) fail_with_last_good(s, non_finite_culprit());
  if (!divergence.temperature_within(sc.sum_v2)) fail_with_last_good(s, divergence.temperature_failure(sc.sum_v2));
}

// The guard on the total energy, on a step whose final evaluation computed it.
template <int D>
void Simulation<D>::State::check_energy(std::uint64_t s) {
  if (!divergence.watches_energy() || final_step != s || !request.energy) return;
  double two_k = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.inv_mass[i] > 0) two_k += dot<D>(p.v[i], p.v[i]) / p.inv_mass[i];
  const std::string what = divergence.energy_failure((0.5 * two_k + potential.energy) / static_cast<double>(p.size()));
  if (!what.empty()) fail_with_last_good(s, what);
}

// " from <label>" of the first force whose energy alone is not finite ("" if none); the forces
// in p.f are kept.
template <int D>
std::string Simulation<D>::State::culprit_energy() {
  for (auto& f : parts.forces) {
    ForceRequest req;
    req.energy = true;
    std::vector<Vec<D>> keep = p.f;
    const ForceResult r = compute_alone<D>(f, force_context(), req);
    p.f = keep;
    if (!std::isfinite(r.energy)) return fmt::format(" from {}", f.spec->label);
  }
  return "";
}

// What is not finite, of which particle, and after which component.
template <int D>
std::string Simulation<D>::State::non_finite_culprit() {
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int k = 0; k < D; ++k) {
      if (!std::isfinite(p.f[i][k]))
        return fmt::format("non-finite force on particle id {} from {}", p.id[i], non_finite_force_source(i));
      if (!std::isfinite(p.x[i][k]) || !std::isfinite(p.v[i][k]))
        return fmt::format("non-finite {} of particle id {} after {}{}",
                           std::isfinite(p.x[i][k]) ? "velocity" : "position", p.id[i],
                           parts.integrator ? parts.integrator->spec->label : std::string("the integrator"),
                           parts.thermostats.empty() ? std::string() : " and " + parts.thermostats.back().spec->label);
    }
  }
  return "";
}

// Which force makes particle i's force non-finite: each one evaluated alone at the current
// positions.
template <int D>
std::string Simulation<D>::State::non_finite_force_source(std::size_t i) {
  for (auto& f : parts.forces) {
    std::fill(p.f.begin(), p.f.end(), Vec<D>{});
    compute_alone<D>(f, force_context(), ForceRequest{});
    if (!std::isfinite(p.f[i][0] + p.f[i][D - 1] + (D == 3 ? p.f[i][1] : 0.0))) return f.spec->label;
  }
  return "a force";
}

// Writes the state at the start of step s as the trajectory's last frame (unless step s - 1 is
// in it already) and throws the error naming it.
template <int D>
void Simulation<D>::State::fail_with_last_good(std::uint64_t s, const std::string& what) {
  std::string saved;
  if (out && !last_good.x.empty()) {
    if (!trajectory_due(s - 1)) {
      last_good.put_back(p);
      try {
        write_frame(s - 1, static_cast<double>(s - 1) * dt);
        out->flush();
      } catch (const std::exception& e) {  // keep the original diagnosis
        throw RunError(fmt::format("step {}: {}; writing the last good state failed too: {}", s, what, e.what()));
      }
    }
    saved = fmt::format("; the last good state (step {}) was written to {}", s - 1, out->path().string());
  }
  throw RunError(fmt::format("step {}: {}{}", s, what, saved));
}

#define MODMD_INSTANTIATE(D)                                          \
  template void Simulation<D>::State::check_state(std::uint64_t);     \
  template void Simulation<D>::State::check_energy(std::uint64_t);    \
  template std::string Simulation<D>::State::culprit_energy();
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

}  // namespace modmd
