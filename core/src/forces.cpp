// Force evaluations: the neighbour list brought up to date (positions wrapped right before a
// build), the forces zeroed and summed, energy and virial on request, history committed only at
// the final stage of a step.
#include <algorithm>

#include "simulation_state.hpp"

namespace modmd {

template <int D>
ForceContext<D> Simulation<D>::State::force_context() {
  return ForceContext<D>{p, box, parts.finder ? &parts.finder->obj->pairs() : nullptr, time, step};
}

template <int D>
void Simulation<D>::State::update_neighbours() {
  if (!parts.finder || !parts.has_pair_forces) return;  // a finder without pair forces has nothing to do
  auto& finder = *parts.finder->obj;
  if (!finder.needs_rebuild(p, box)) return;
  wrap_positions();
  finder.build(p, box);
  ++counters.builds;
}

template <int D>
void Simulation<D>::State::wrap_positions() {
  const std::size_t n = p.size();
  if (p.has_image()) {
#pragma omp parallel for schedule(static) if (n >= parallel_min)
    for (std::size_t i = 0; i < n; ++i) box.wrap(p.x[i], p.image[i]);
  } else {
#pragma omp parallel for schedule(static) if (n >= parallel_min)
    for (std::size_t i = 0; i < n; ++i) {
      IVec<D> uncounted{};
      box.wrap(p.x[i], uncounted);
    }
  }
}

template <int D>
ForceResult Simulation<D>::State::sum_forces(const ForceRequest& req, bool accept_history) {
  parallel_fill(p.f, Vec<D>{});
  if (req.per_particle_energy) {
    auto& e = p.field(fields::energy);
    std::fill(e.begin(), e.end(), 0.0);
  }
  if (p.has_field(fields::torque)) {  // summed like the forces (frictional grains only)
    auto& t = p.field(fields::torque);
    std::fill(t.begin(), t.end(), 0.0);
  }
  auto ctx = force_context();
  ForceResult r;
  for (auto& f : parts.forces) {
    try {
      if (accept_history && f.obj->has_history()) f.obj->accept_and_compute(ctx, req, r);
      else f.obj->compute(ctx, req, r);
    } catch (const RunError&) {
      throw;
    } catch (const std::exception& e) {
      throw RunError(fmt::format("step {}: {} failed: {}", step, f.spec->label, e.what()));
    }
  }
  return r;
}

template <int D>
void Simulation<D>::State::compute_forces(Stage stage) {
  const auto t0 = Clock::now();
  update_neighbours();
  const auto t1 = Clock::now();
  counters.neighbour_seconds += std::chrono::duration<double>(t1 - t0).count();
  ForceRequest req = stage == Stage::Final ? request : ForceRequest{};
  req.final_stage = stage == Stage::Final;
  const ForceResult r = sum_forces(req, req.final_stage);
  ++counters.evaluations;
  counters.force_seconds += std::chrono::duration<double>(Clock::now() - t1).count();
  if (req.final_stage) {
    potential = r;
    final_step = step;
  }
}

#define MODMD_INSTANTIATE(D)                                                                \
  template ForceContext<D> Simulation<D>::State::force_context();                           \
  template void Simulation<D>::State::update_neighbours();                                  \
  template void Simulation<D>::State::wrap_positions();                                     \
  template ForceResult Simulation<D>::State::sum_forces(const ForceRequest&, bool);         \
  template void Simulation<D>::State::compute_forces(Stage);
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

}  // namespace modmd
