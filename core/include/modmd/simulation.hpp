#pragma once
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "modmd/component.hpp"
#include "modmd/scene.hpp"

namespace modmd {

class H5mdWriter;

struct RunOptions {
  bool progress = false;  // a progress line on stderr (the CLI enables it on a terminal)
  // Called for every scalar observable sample (tools and tests that want the time series
  // without reading the output file).
  std::function<void(const std::string& name, std::uint64_t step, double time, double value)> on_scalar;
};

struct RunSummary {
  std::uint64_t steps = 0;
  double seconds = 0;  // wall time of the step loop
  std::uint64_t force_evaluations = 0;
  std::uint64_t neighbour_builds = 0;
  double neighbour_seconds = 0;  // wall time spent in neighbour-list checks and builds
  double force_seconds = 0;      // wall time spent in force evaluations (including step 0)
  std::size_t particles = 0;
  std::map<std::string, double> last;  // last value of every scalar observable
  std::map<std::string, BlockEstimate> averages;  // block average of every scalar observable
};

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
  RunSummary run(const RunOptions& opts = {});

  // Evaluates every force at the current positions (forces into particles().f) and returns the
  // total energy and virial. For tests and tools; does not commit force history.
  ForceResult evaluate(bool energy, bool virial);

  Particles<D>& particles();
  Box<D>& box();
  const PairList* pairs() const;

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Loads the dimension from the scene and runs it: what `modmd run` does.
RunSummary run_scene(const Scene& scene, const RunOptions& opts = {});

}  // namespace modmd
