#pragma once
// The state behind Simulation<D> (core-internal, not installed): the scene's components, the
// particles and box, the step, the output, the last good state and the schedules of the step
// loop. Its member functions are defined by responsibility:
//   components.cpp           instantiating, checking and setting up the components
//   forces.cpp               neighbour list updates and force evaluations
//   sampling.cpp             which steps sample, the analyzers' samples, trajectory frames
//   failure_diagnostics.cpp  non-finite values, the divergence guard, naming the culprit
//   run_checkpoints.cpp      checkpoint snapshots, failure checkpoints, Simulation::restore
//   step_loop.cpp            Simulation::run
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "guard.hpp"
#include "modmd/checkpoint.hpp"
#include "modmd/error.hpp"
#include "modmd/h5md.hpp"
#include "modmd/memory.hpp"
#include "modmd/run_files.hpp"
#include "modmd/simulation.hpp"
#include "schedule.hpp"
#include "threads.hpp"

namespace modmd {

using Clock = Schedule::Clock;

// "force[0]" from "force[0] (lennard-jones)": the component's place in the scene, which names
// its random stream and its part of a checkpoint.
inline std::string base_label(const ComponentSpec& spec) { return spec.label.substr(0, spec.label.find(' ')); }

// One component of the scene: the plugin's object, its scene entry and its random stream.
template <class T>
struct ComponentEntry {
  std::unique_ptr<T> obj;
  const ComponentSpec* spec = nullptr;
  Rng rng;
};
// An analyzer samples on the steps of its schedule (`every`).
template <int D>
struct AnalyzerEntry : ComponentEntry<Analyzer<D>> {
  Schedule schedule;
};

// The scene's components by kind.
template <int D>
struct Components {
  std::vector<ComponentEntry<Initializer<D>>> inits;
  std::optional<ComponentEntry<NeighbourFinder<D>>> finder;
  std::vector<ComponentEntry<Force<D>>> forces;
  std::optional<ComponentEntry<Integrator<D>>> integrator;
  std::vector<ComponentEntry<Thermostat<D>>> thermostats;  // applied in scene order
  std::vector<AnalyzerEntry<D>> analyzers;
  std::vector<const Force<D>*> const_forces;  // every force, as the analyzers see them
  bool has_pair_forces = false;               // a force with a cutoff: the finder has work

  // fn(entry) for every component that takes part in the steps (not the initializers), in the
  // order their states are saved and restored.
  template <class F>
  void for_each_stepping(F&& fn) {
    each_stepping(*this, fn);
  }
  template <class F>
  void for_each_stepping(F&& fn) const {
    each_stepping(*this, fn);
  }

 private:
  template <class Self, class F>
  static void each_stepping(Self& self, F& fn) {
    if (self.finder) fn(*self.finder);
    for (auto& e : self.forces) fn(e);
    if (self.integrator) fn(*self.integrator);
    for (auto& e : self.thermostats) fn(e);
    for (auto& e : self.analyzers) fn(e);
  }
};

// The particles as they were at the start of the current step: written as the last good frame
// and into the failure checkpoint when the step fails.
template <int D>
struct LastGoodState {
  std::vector<Vec<D>> x, v;
  std::vector<IVec<D>> image;

  // The memory, before the step loop (not in its first timed step; huge pages for large
  // systems, modmd/memory.hpp).
  void allocate_for(const Particles<D>& p) {
    resize_large(x, p.size());
    resize_large(v, p.size());
    if (p.has_image()) image.resize(p.size());
  }
  bool holds(const Particles<D>& p) const { return !x.empty() && x.size() == p.size(); }
  void save(const Particles<D>& p) {
    parallel_copy_both(x, p.x, v, p.v);
    if (p.has_image()) parallel_copy(image, p.image);
  }
  // Positions, velocities and image counters back into p (the forces are left as they are).
  void put_back(Particles<D>& p) const {
    p.x = x;
    p.v = v;
    if (p.has_image() && image.size() == p.size()) p.image = image;
  }
};

// Work done so far, kept in checkpoints (evaluations, builds) and reported in RunSummary.
struct RunCounters {
  std::uint64_t evaluations = 0;   // force evaluations
  std::uint64_t builds = 0;        // neighbour-list builds
  double neighbour_seconds = 0;    // wall time in neighbour-list checks and builds
  double force_seconds = 0;        // wall time in the forces
};

template <int D>
struct Simulation<D>::State {
  const Scene scene;  // a copy: specs point into it, and it keeps the plugin libraries loaded
  Particles<D> p;
  Box<D> box;
  bool box_set = false;
  std::vector<Diagnostic> diags;  // problems found while wiring the scene (SceneError)
  Components<D> parts;
  int threads = 1;

  // the step
  double dt = 0;
  double time = 0;
  std::uint64_t step = 0;
  ForceRequest request;              // what the next Stage::Final evaluation computes
  ForceResult potential;             // from the last Stage::Final evaluation
  std::uint64_t final_step = ~0ull;  // step of the last Stage::Final evaluation
  RunCounters counters;
  LastGoodState<D> last_good;
  DivergenceGuard divergence;

  // output and schedules
  std::unique_ptr<H5mdWriter> out;
  std::map<std::string, std::pair<std::vector<double>, std::string>> series;  // every scalar and its unit
  std::function<void(const std::string&, std::uint64_t, double, double)> on_scalar;
  Schedule trajectory_schedule;  // [output] trajectory_every
  Schedule checkpoint_schedule;  // [output] checkpoint_every, checkpoint_seconds; SIGUSR1

  // checkpoints and run files
  std::optional<CheckpointData> restored;  // set by restore(): run() goes on from there
  std::uint64_t checkpoints = 0;
  std::string last_checkpoint;
  std::vector<FileLock> locks;  // the output and checkpoint files, from restore() or run() on
  std::string run_id;           // in the output and every checkpoint (modmd/run_files.hpp)
  bool run_open = false;        // run() has done step 0 (or resumed) and the last step is not done

  explicit State(const Scene& sc);

  // ---- components.cpp ----
  void instantiate_components();
  template <class T>
  ComponentEntry<T> make(const ComponentSpec& spec);
  // Runs a component call; a ParamError becomes a diagnostic at the key, anything else at the table.
  template <class F>
  bool guard(const ComponentSpec& spec, F&& fn) {
    try {
      fn();
      return true;
    } catch (const ParamError& e) {
      auto it = spec.key_where.find(e.key);
      diags.push_back({it != spec.key_where.end() ? it->second : spec.where,
                       fmt::format("{}: '{}': {}", spec.label, e.key, e.what())});
    } catch (const std::exception& e) {
      diags.push_back({spec.where, fmt::format("{}: {}", spec.label, e.what())});
    }
    return false;
  }
  void throw_if_diagnosed() const {
    if (!diags.empty()) throw SceneError(diags);
  }
  void scene_box(Box<D>& b, bool& b_set) const;
  std::optional<std::size_t> plan_initializers(Box<D>& b, bool& b_set);
  void run_initializers();
  void check_box_and_particles(std::size_t n);
  void allocate_fields();
  void setup_components();
  void setup_forces(const Threads& run_threads);
  void setup_finder(const Threads& run_threads, double cutoff);
  void check_energy_drift_has_sampler();
  void check_frame_fields();
  void setup_guard();
  void lock_files() {
    if (locks.empty()) locks = lock_run_files(scene.settings);
  }

  // ---- forces.cpp ----
  ForceContext<D> force_context();
  void update_neighbours();
  void wrap_positions();
  // Zeroes the forces and adds every force's (and, as requested, the energy and virial); with
  // accept_history the forces with history commit it (accept_and_compute) instead of compute.
  ForceResult sum_forces(const ForceRequest& req, bool accept_history);
  // The evaluation the integrator asks for: the neighbour list, then sum_forces, timed and
  // counted; Stage::Final computes `request` and commits history.
  void compute_forces(Stage stage);

  // ---- sampling.cpp ----
  bool trajectory_due(std::uint64_t s) const;
  bool any_sample(std::uint64_t s) const;
  ForceRequest request_for(std::uint64_t s) const;
  struct Recorder;  // the analyzers' ObservableSink
  void sample(std::uint64_t s);
  void sample_analyzers(std::uint64_t s, Recorder& rec, bool& wrote);
  void write_frame(std::uint64_t s, double t);

  // ---- failure_diagnostics.cpp ----
  void check_state(std::uint64_t s);
  void check_energy(std::uint64_t s);
  std::string culprit_energy();
  std::string non_finite_culprit();
  std::string non_finite_force_source(std::size_t i);
  [[noreturn]] void fail_with_last_good(std::uint64_t s, const std::string& what);

  // ---- run_checkpoints.cpp ----
  // A checkpoint file exists for every run with an output (for signals and failures);
  // scheduled checkpoints only with checkpoint_every or checkpoint_seconds.
  bool checkpointing() const { return !scene.settings.checkpoint_file.empty(); }
  bool checkpoints_scheduled() const { return checkpointing() && checkpoint_schedule.periodic(); }
  CheckpointData snapshot() const;
  void snapshot_particles(CheckpointData& c) const;
  void write_checkpoint_now();
  std::string write_failure_checkpoint(std::uint64_t s);
  void check_checkpoint_components(const CheckpointData& c, const std::filesystem::path& file) const;
  void restore_particles(const CheckpointData& c, const std::filesystem::path& file);
  void restore_components(CheckpointData& c, const std::filesystem::path& file);
  void restore_counters(const CheckpointData& c);

  // ---- step_loop.cpp ----
  void open_output(bool overwrite);
  std::uint64_t start_or_resume();
  std::uint64_t begin_or_go_on(const RunOptions& opts);
  // The output closed before its locks are released (the run has ended, or it is abandoned).
  void close_files() {
    out.reset();
    locks.clear();
  }
  void sort_particles_if_due();
  void advance(std::uint64_t s, ForceEvaluator<D>& eval);
  std::map<std::string, BlockEstimate> finish_run(bool stop_requested);
  RunSummary summary(std::uint64_t first, double seconds, bool interrupted, const RunCounters& before) const;
  void finish_analyzers();
};

// Where the analyzers' and thermostats' samples go: the series kept for the block averages,
// RunOptions::on_scalar and the output file, at the current step and time.
template <int D>
struct Simulation<D>::State::Recorder : ObservableSink {
  State& st;
  explicit Recorder(State& s) : st(s) {}
  void scalar(const std::string& name, double value, const std::string& unit) override;
  void vector(const std::string& name, std::span<const double> v, const std::string& unit) override;
};

}  // namespace modmd
