#pragma once
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "modmd/component.hpp"
#include "modmd/pair_list.hpp"
#include "modmd/scene.hpp"

namespace modmd {

class H5mdWriter;

struct RunOptions {
  bool progress = false;  // a progress line on stderr where modmd::progress_shown() (modmd/progress.hpp)
  // Called for every scalar observable sample (tools and tests that want the time series
  // without reading the output file).
  std::function<void(const std::string& name, std::uint64_t step, double time, double value)> on_scalar;
  // An existing output or checkpoint file is replaced by a new run only when true (the CLI sets
  // it from --overwrite; modmd::check_new_run_files).
  bool overwrite = true;
  // The last step of this call; absent: the scene's [run] steps, the end of the run. A call
  // that stops before [run] steps (here or by `stop`) leaves the run open: a checkpoint
  // written, the output flushed (complete = 0) and kept open with its files locked, and the
  // next run() goes on with the following step exactly as one run would have (the Python
  // module's Simulation.run(steps)).
  std::optional<std::uint64_t> until;
  // Set asynchronously (signal handlers): checked after every step. stop: write a checkpoint,
  // flush the output (not complete) and return with RunSummary::interrupted. checkpoint: write
  // a checkpoint and go on (then cleared by the pipeline).
  volatile std::sig_atomic_t* stop = nullptr;
  volatile std::sig_atomic_t* checkpoint = nullptr;
  // Called right before the step loop starts, with the step before its first (0, or the
  // checkpoint's step), and after every step, with its number (benchmarks time the steps this
  // way: `modmd run --step-times`). Not called per particle: the cost is one call per step.
  std::function<void(std::uint64_t step)> on_step;
};

struct RunSummary {
  std::uint64_t steps = 0;
  double seconds = 0;  // wall time of the step loop
  std::uint64_t force_evaluations = 0;
  std::uint64_t neighbour_builds = 0;
  double neighbour_seconds = 0;  // wall time spent in neighbour-list checks and builds
  double force_seconds = 0;      // wall time spent in force evaluations (including step 0)
  double loop_neighbour_seconds = 0;  // the step loop's share of neighbour_seconds
  double loop_force_seconds = 0;      // the step loop's share of force_seconds
  std::size_t particles = 0;
  int threads = 1;                 // threads of the run ([run] threads, OMP_NUM_THREADS)
  std::map<std::string, double> last;  // last value of every scalar observable
  std::map<std::string, BlockEstimate> averages;  // block average of every scalar observable
  bool interrupted = false;        // stopped by RunOptions::stop before the last step
  std::uint64_t first_step = 1;    // 1, the checkpoint's step + 1 after restore(), or the step
                                   // after the previous call's last (RunOptions::until)
  std::uint64_t checkpoints = 0;   // checkpoints written
  std::string last_checkpoint;     // path of the newest one ("" if none)
};

// What Simulation::validate found: the scene's number of particles, and whether they were
// created to check it.
struct Validation {
  std::size_t particles = 0;
  bool created = true;
};
// `modmd validate` creates the particles of a scene only up to this many (about 10 MB): larger
// scenes are checked from their initializers' plans (Initializer::plan).
inline constexpr std::size_t validate_create_limit = 100000;

// A scene bound to its components for one dimension: the pipeline and the step loop.
//   Simulation<3> sim(scene);   // instantiates every component (SceneError on bad parameters)
//   sim.initialize();           // initializers, combination checks, setup (SceneError)
//   sim.run();                  // step 0 sampling, the steps, output
template <int D>
class Simulation {
 public:
  explicit Simulation(const Scene& scene);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  void initialize();
  // `modmd validate`: the checks of initialize() (SceneError). A scene of more than
  // validate_create_limit particles whose initializers can all plan (Initializer::plan) is
  // checked without creating the particles: the components' setup() then sees none, so checks
  // that need them (a cutoff taken from the radii) are left to initialize() at the start of a run.
  Validation validate();
  // Instead of initialize(): the state of a checkpoint (docs/reliability.md). The scene must
  // have the same components (section, position and plugin) as the run that wrote it; run()
  // then goes on from the checkpoint's step and appends to its output file, which must be that
  // run's (the same run id). Anything that does not fit throws Refusal.
  void restore(const std::filesystem::path& checkpoint);
  // restore() and run() lock the output and checkpoint files first (modmd::FileLock); run()
  // releases them when the run ends (its last step done), the destructor otherwise.
  RunSummary run(const RunOptions& opts = {});

  // After positions or velocities in particles() were changed between run() calls: the
  // positions wrapped, the neighbour list rebuilt and the forces computed at the new state
  // (committing force history), so that the next step starts from it.
  void state_changed();

  // A scalar observable sampled at the current step, recorded as an analyzer's is (the output's
  // /observables/<name>, the block average at the end, RunOptions::on_scalar): for analyzers
  // outside the scene, called from RunOptions::on_step (the Python module's add_analyzer).
  void record(const std::string& name, double value, const std::string& unit);

  // The step last done (0 before the first) and its time.
  std::uint64_t step() const;
  double time() const;

  // Evaluates every force at the current positions (forces into particles().f) and returns the
  // total energy and virial, through the step loop's force path (the neighbour list updated
  // first). For tests and tools; does not commit force history and is not counted as a force
  // evaluation of the run.
  ForceResult evaluate(bool energy, bool virial);

  Particles<D>& particles();
  Box<D>& box();
  const PairList* pairs() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Loads the dimension from the scene and runs it: what `modmd run` does. With a checkpoint
// path, restores it instead of running the initializers.
RunSummary run_scene(const Scene& scene, const RunOptions& opts = {}, const std::filesystem::path& restart = {});

}  // namespace modmd
