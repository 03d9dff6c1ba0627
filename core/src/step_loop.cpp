// The step loop, Simulation<D>::run: the output opened (a new run, or appended to after
// restore()), step 0, then per step the integrator (which asks for force evaluations), the
// thermostats, the checks, sampling and checkpoints; at the end the final checkpoint, the
// analyzers' results and the block averages.
#include <cstdio>

#include "modmd/progress.hpp"
#include "simulation_state.hpp"

namespace modmd {
namespace {

// What the integrator calls for forces (one virtual call per force evaluation).
template <int D, class State>
struct StepEvaluator : ForceEvaluator<D> {
  State& st;
  explicit StepEvaluator(State& s) : st(s) {}
  void evaluate(Stage stage) override { st.compute_forces(stage); }
  std::uint64_t evaluations() const override { return st.counters.evaluations; }
};

// The run's progress line: "step 1200/5000  3400 steps/s" (modmd/progress.hpp adds elapsed and ETA).
void show_step(ProgressLine& line, std::uint64_t s, std::uint64_t first, std::uint64_t steps, Clock::time_point t0,
               Clock::time_point now) {
  const double done = static_cast<double>(s - first + 1);
  const double rate = done / std::max(std::chrono::duration<double>(now - t0).count(), 1e-9);
  line.show(fmt::format("step {}/{}  {:.0f} steps/s", s, steps, rate), done / static_cast<double>(steps - first + 1),
            now);
}

bool stop_requested(const RunOptions& opts) { return opts.stop && *opts.stop; }

}  // namespace

// Appends to the checkpoint's output after restore(); otherwise a new run (also a restart into
// another output, e.g. when the old one was damaged by a full disk: it then holds the steps
// after the checkpoint).
template <int D>
void Simulation<D>::State::open_output(bool overwrite) {
  const auto& S = scene.settings;
  if (restored && records_output(*restored, S.output_file)) {
    out = std::make_unique<H5mdWriter>(S.output_file, D, restored->output_lengths, S.units);
    return;
  }
  check_new_run_files(S, overwrite);
  run_id = new_run_id();
  if (S.output_file.empty()) return;
  std::vector<double> edges(box.lengths().begin(), box.lengths().end());
  std::vector<bool> periodic(box.periodic().begin(), box.periodic().end());  // as initialized
  out = std::make_unique<H5mdWriter>(S.output_file, D, S.author, scene.resolved_toml, periodic,
                                     S.trajectory_every > 0, edges, run_id, S.units);
}

// Step 0 of a new run (forces, checks, sampling at the initial state), or the forces of a
// failure checkpoint, which holds none (no sampling: the failed run's output has that step
// already). Returns the first step of the loop.
template <int D>
std::uint64_t Simulation<D>::State::start_or_resume() {
  if (restored) {
    if (!restored->exact) {
      request = ForceRequest{};
      compute_forces(Stage::Final);
    }
    restored.reset();  // the particle arrays are in place; free the copy
    return step + 1;
  }
  step = 0;
  time = 0;
  request = request_for(0);
  compute_forces(Stage::Final);
  check_state(0);
  check_energy(0);
  sample(0);
  return 1;
}

// Between steps only: the finder's memory-locality order, when it asks for one.
template <int D>
void Simulation<D>::State::sort_particles_if_due() {
  if (!parts.finder || !parts.has_pair_forces || !parts.finder->obj->sort_due()) return;
  std::vector<std::uint32_t> order;  // (4 bytes per particle, only needed here)
  parts.finder->obj->sort_order(p, order);
  if (order.size() == p.size()) p.reorder(order);
}

// One step: the integrator, the thermostats, the checks, and sampling when due.
template <int D>
void Simulation<D>::State::advance(std::uint64_t s, ForceEvaluator<D>& eval) {
  last_good.save(p);
  const bool sampled = any_sample(s);
  request = sampled ? request_for(s) : ForceRequest{};
  step = s;
  StepContext<D> ctx{p, box, eval, time, s};
  try {
    parts.integrator->obj->step(ctx);
  } catch (const RunError&) {
    throw;
  } catch (const std::exception& e) {
    throw RunError(fmt::format("step {}: {} failed: {}", s, parts.integrator->spec->label, e.what()));
  }
  time = static_cast<double>(s) * dt;
  for (auto& t : parts.thermostats) {
    ThermostatContext<D> tc{p, box, time, dt, s};
    try {
      t.obj->apply(tc);
    } catch (const std::exception& e) {
      throw RunError(fmt::format("step {}: {} failed: {}", s, t.spec->label, e.what()));
    }
  }
  check_state(s);
  if (!sampled) return;
  if (final_step != s && (request.energy || request.virial || request.per_particle_energy))
    compute_forces(Stage::Final);
  check_energy(s);
  sample(s);
}

template <int D>
void Simulation<D>::State::finish_analyzers() {
  Recorder rec(*this);
  for (auto& a : parts.analyzers) {
    try {
      a.obj->finish(rec);
    } catch (const RunError&) {
      throw;
    } catch (const std::exception& e) {
      throw RunError(
          fmt::format("after step {}: {} failed at the end of the run: {}", step, a.spec->label, e.what()));
    }
  }
}

// After the last step: the final state checkpointed before the analyzers' finish() (a
// continued run with more steps starts there), their results, the block averages
// (/observables/<name>/{mean,error}, docs/pipeline.md), the output marked complete.
template <int D>
std::map<std::string, BlockEstimate> Simulation<D>::State::finish_run(bool stop_requested) {
  if (checkpoint_schedule.periodic() || stop_requested) write_checkpoint_now();
  finish_analyzers();
  std::map<std::string, BlockEstimate> averages;
  for (const auto& [name, ser] : series) {
    const BlockEstimate b = block_average(ser.first);
    averages[name] = b;
    if (out) out->summary(name, b.mean, b.error, b.block, ser.second);
  }
  if (out) out->mark_complete();
  return averages;
}

// The run's summary without the averages (finish_run's); `before`: the counters at the start
// of the loop.
template <int D>
RunSummary Simulation<D>::State::summary(std::uint64_t first, double seconds, bool interrupted,
                                         const RunCounters& before) const {
  RunSummary sum;
  sum.interrupted = interrupted;
  sum.first_step = first;
  sum.checkpoints = checkpoints;
  sum.last_checkpoint = last_checkpoint;
  sum.steps = step;
  sum.seconds = seconds;
  sum.force_evaluations = counters.evaluations;
  sum.neighbour_builds = counters.builds;
  sum.neighbour_seconds = counters.neighbour_seconds;
  sum.force_seconds = counters.force_seconds;
  sum.loop_neighbour_seconds = counters.neighbour_seconds - before.neighbour_seconds;
  sum.loop_force_seconds = counters.force_seconds - before.force_seconds;
  sum.particles = p.size();
  sum.threads = threads;
  for (const auto& [name, ser] : series)
    if (!ser.first.empty()) sum.last[name] = ser.first.back();
  return sum;
}

// The first call of run() opens the output and does step 0 (or resumes a checkpoint); a later
// call, after one that stopped before [run] steps, goes on with the next step. Returns the
// first step of the loop.
template <int D>
std::uint64_t Simulation<D>::State::begin_or_go_on(const RunOptions& opts) {
  if (run_open) return step + 1;
  checkpoint_schedule.or_on_request(opts.checkpoint);
  lock_files();
  open_output(opts.overwrite);
  setup_guard();
  const std::uint64_t first = start_or_resume();
  run_open = true;
  return first;
}

// The loop itself; each step's work is in advance(), the rest here is O(1) per step.
template <int D>
RunSummary Simulation<D>::run(const RunOptions& opts) {
  auto& st = *s_;
  const auto& S = st.scene.settings;
  st.on_scalar = opts.on_scalar;
  const std::uint64_t first = st.begin_or_go_on(opts);
  const std::uint64_t last = std::min(opts.until.value_or(S.steps), S.steps);
  StepEvaluator<D, State> eval(st);
  st.last_good.allocate_for(st.p);
  ProgressLine progress(opts.progress && progress_shown());
  if (opts.on_step) opts.on_step(first - 1);
  const RunCounters before = st.counters;
  const auto t0 = Clock::now();
  progress.restart(t0);
  st.checkpoint_schedule.restart_clock(t0);
  bool interrupted = false;
  for (std::uint64_t s = first; s <= last; ++s) {
    try {
      st.sort_particles_if_due();
      st.advance(s, eval);
      if (opts.on_step) opts.on_step(s);
      // Checkpoints at the end of a step: before stopping or pausing, on schedule and on
      // request (SIGUSR1).
      const bool stop = stop_requested(opts);
      if (stop || (s == last && s < S.steps)) {
        st.write_checkpoint_now();
        interrupted = stop && s < S.steps;
        if (s < S.steps) break;
      }
      const auto now = Clock::now();
      if (st.checkpoint_schedule.due(s, now) && s < S.steps) {  // the last step's is written by finish_run
        st.write_checkpoint_now();
        st.checkpoint_schedule.restart_clock(now);
      }
      if (progress.due(s == last, now)) show_step(progress, s, first, last, t0, now);
    } catch (const RunError& e) {
      throw RunError(e.what() + st.write_failure_checkpoint(s));
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  progress.end();
  std::map<std::string, BlockEstimate> averages;
  const bool ended = st.step == S.steps;
  if (ended) averages = st.finish_run(stop_requested(opts));
  if (st.out) st.out->flush();
  if (ended) {
    st.close_files();
    st.run_open = false;
  }
  RunSummary sum = st.summary(first, seconds, interrupted, before);
  sum.averages = std::move(averages);
  return sum;
}

template RunSummary Simulation<2>::run(const RunOptions&);
template RunSummary Simulation<3>::run(const RunOptions&);

}  // namespace modmd
