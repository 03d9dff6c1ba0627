// Simulation<D>: a scene bound to its components. Construction instantiates them, initialize()
// and validate() run the initializers (or their plans) and the checks, evaluate() is the step
// loop's force path for tests and tools; run() is in step_loop.cpp, restore() in
// run_checkpoints.cpp, the state behind it in simulation_state.hpp.
#include "modmd/simulation.hpp"

#include "simulation_state.hpp"

namespace modmd {

template <int D>
Simulation<D>::Simulation(const Scene& scene) : s_(std::make_unique<State>(scene)) {
  s_->threads = resolve_threads(s_->scene.settings.threads);
  s_->instantiate_components();
}

// Out of line, where State is complete. A run left open (RunOptions::until, stop) keeps its
// output, with complete = 0, as its last run() call flushed it.
template <int D>
Simulation<D>::~Simulation() {
  s_->close_files();
}

template <int D>
void Simulation<D>::initialize() {
  auto& st = *s_;
  st.scene_box(st.box, st.box_set);
  st.allocate_fields();
  st.run_initializers();
  st.check_box_and_particles(st.p.size());
  st.setup_components();
  st.check_frame_fields();
}

template <int D>
Validation Simulation<D>::validate() {
  auto& st = *s_;
  Box<D> box;
  bool box_set = false;
  st.scene_box(box, box_set);
  const auto n = st.plan_initializers(box, box_set);
  if (!n || *n <= validate_create_limit) {
    initialize();
    return {st.p.size(), true};
  }
  st.box = box;
  st.box_set = box_set;
  st.allocate_fields();
  st.check_box_and_particles(*n);
  st.setup_components();  // with no particles (Initializer::plan)
  st.check_frame_fields();
  return {*n, false};
}

template <int D>
ForceResult Simulation<D>::evaluate(bool energy, bool virial) {
  auto& st = *s_;
  st.update_neighbours();
  ForceRequest req;
  req.energy = energy;
  req.virial = virial;
  return st.sum_forces(req, /*accept_history=*/false);
}

// Before the run's first call of run() the forces are left to step 0.
template <int D>
void Simulation<D>::state_changed() {
  auto& st = *s_;
  if (st.parts.finder && st.parts.has_pair_forces) {
    st.wrap_positions();
    st.parts.finder->obj->build(st.p, st.box);
    ++st.counters.builds;
  }
  if (!st.run_open) return;
  st.request = ForceRequest{};
  st.compute_forces(Stage::Final);
}

template <int D>
std::uint64_t Simulation<D>::step() const {
  return s_->step;
}
template <int D>
double Simulation<D>::time() const {
  return s_->time;
}

template <int D>
Particles<D>& Simulation<D>::particles() {
  return s_->p;
}
template <int D>
Box<D>& Simulation<D>::box() {
  return s_->box;
}
template <int D>
const PairList* Simulation<D>::pairs() const {
  return s_->parts.finder ? &s_->parts.finder->obj->pairs() : nullptr;
}

// Member by member: run() and restore() are instantiated in their own files.
#define MODMD_INSTANTIATE(D)                                        \
  template Simulation<D>::Simulation(const Scene&);                 \
  template Simulation<D>::~Simulation();                            \
  template void Simulation<D>::initialize();                        \
  template Validation Simulation<D>::validate();                    \
  template ForceResult Simulation<D>::evaluate(bool, bool);         \
  template void Simulation<D>::state_changed();                     \
  template std::uint64_t Simulation<D>::step() const;               \
  template double Simulation<D>::time() const;                      \
  template Particles<D>& Simulation<D>::particles();                \
  template Box<D>& Simulation<D>::box();                            \
  template const PairList* Simulation<D>::pairs() const;
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

RunSummary run_scene(const Scene& scene, const RunOptions& opts, const std::filesystem::path& restart) {
  return with_dimension(scene, [&](auto d) {
    Simulation<d()> sim(scene);
    if (restart.empty()) sim.initialize();
    else sim.restore(restart);
    return sim.run(opts);
  });
}

}  // namespace modmd
