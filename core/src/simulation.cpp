// The pipeline: instantiates the scene's components, checks their combination, and runs the
// step loop with compute-on-demand energy and virial, sampling and H5MD output.
#include "modmd/simulation.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numeric>
#include <set>

#include "guard.hpp"
#include "modmd/checkpoint.hpp"
#include "modmd/pair_list.hpp"
#include "modmd/error.hpp"
#include "modmd/h5md.hpp"
#include "modmd/parallel.hpp"
#include "modmd/run_files.hpp"

namespace modmd {

// Per-step array work of the pipeline, split over the run's threads (large arrays only: below
// that the fork costs more than the loop).
namespace {
template <class T>
void parallel_copy(std::vector<T>& dst, const std::vector<T>& src) {
  dst.resize(src.size());
  const std::size_t n = src.size();
  T* d = dst.data();
  const T* s = src.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) d[i] = s[i];
}
// good_x = x and good_v = v in one parallel region (each region is a fork and a join).
template <class T>
void parallel_copy2(std::vector<T>& d1, const std::vector<T>& s1, std::vector<T>& d2, const std::vector<T>& s2) {
  d1.resize(s1.size());
  d2.resize(s2.size());
  const std::size_t n = std::min(s1.size(), s2.size());
  T *a = d1.data(), *b = d2.data();
  const T *x = s1.data(), *y = s2.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = x[i];
    b[i] = y[i];
  }
}
template <class T>
void parallel_fill(std::vector<T>& dst, const T& value) {
  const std::size_t n = dst.size();
  T* d = dst.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) d[i] = value;
}
}  // namespace

int resolve_threads(int requested) {
  int n = requested;
  if (n <= 0) {
    const char* env = std::getenv("OMP_NUM_THREADS");
    n = env && *env ? std::atoi(env) : 1;  // "4" or "4,2": the first level
    if (n <= 0) n = 1;
  }
#ifdef _OPENMP
  omp_set_num_threads(n);
  return omp_get_max_threads();
#else
  return 1;
#endif
}

namespace {
using Clock = std::chrono::steady_clock;

std::string base_label(const ComponentSpec& spec) {  // "force[0]" from "force[0] (lennard-jones)"
  return spec.label.substr(0, spec.label.find(' '));
}
}  // namespace

BlockEstimate block_average(std::span<const double> series) {
  BlockEstimate b;
  b.samples = series.size();
  if (series.empty()) return b;
  std::vector<double> x(series.begin(), series.end());
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  b.mean = mean;
  // err_l = sqrt(var_l / (n_l - 1)) at each blocking level l; its uncertainty err_l / sqrt(2 (n_l - 1)).
  std::vector<double> err, unc;
  std::vector<std::size_t> len;
  std::size_t block = 1;
  while (x.size() >= 4) {
    const double n = static_cast<double>(x.size());
    double var = 0;
    for (double v : x) var += (v - mean) * (v - mean);
    var /= n;
    err.push_back(std::sqrt(var / (n - 1)));
    unc.push_back(err.back() / std::sqrt(2.0 * (n - 1)));
    len.push_back(block);
    std::vector<double> y(x.size() / 2);
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = 0.5 * (x[2 * i] + x[2 * i + 1]);
    x.swap(y);
    block *= 2;
  }
  if (err.empty()) {  // too short to block: the naive estimate
    const double n = static_cast<double>(x.size());
    double var = 0;
    for (double v : x) var += (v - mean) * (v - mean);
    b.error = n > 1 ? std::sqrt(var / (n * (n - 1))) : 0.0;
    return b;
  }
  // The plateau: the first level whose error agrees with every later one within their uncertainty;
  // without one, the largest error seen (a conservative estimate for a too-short series).
  std::size_t pick = err.size();
  for (std::size_t l = 0; l < err.size() && pick == err.size(); ++l) {
    bool flat = true;
    for (std::size_t m = l + 1; m < err.size(); ++m)
      if (err[m] > err[l] + 2.0 * std::max(unc[l], unc[m])) flat = false;
    if (flat) pick = l;
  }
  if (pick == err.size()) pick = static_cast<std::size_t>(std::max_element(err.begin(), err.end()) - err.begin());
  b.error = err[pick];
  b.block = len[pick];
  return b;
}

template <int D>
struct Simulation<D>::State {
  const Scene scene;  // a copy: specs point into it, and it keeps the plugin libraries loaded
  Particles<D> p;
  Box<D> box;
  bool box_set = false;
  std::vector<Diagnostic> diags;

  template <class T>
  struct Entry {
    std::unique_ptr<T> obj;
    const ComponentSpec* spec = nullptr;
    Rng rng;
  };
  std::vector<Entry<Initializer<D>>> inits;
  std::optional<Entry<NeighbourFinder<D>>> finder;
  std::vector<Entry<Force<D>>> forces;
  std::vector<Force<D>*> pair_forces, history_forces;
  std::vector<const Force<D>*> const_forces;
  std::optional<Entry<Integrator<D>>> integrator;
  std::vector<Entry<Thermostat<D>>> thermostats;  // applied in scene order
  std::vector<Entry<Analyzer<D>>> analyzers;

  // step state
  double dt = 0;
  double time = 0;
  std::uint64_t step = 0;
  ForceRequest request;       // what the next Stage::Final evaluation computes
  ForceResult potential;      // from the last Stage::Final evaluation
  std::uint64_t final_step = ~0ull;  // step of the last Stage::Final evaluation
  std::uint64_t evaluations = 0;
  std::uint64_t builds = 0;
  double neighbour_seconds = 0, force_seconds = 0;  // wall time in the finder and in the forces
  bool need_energy_field = false;
  int threads = 1;

  std::unique_ptr<H5mdWriter> out;
  std::map<std::string, double> last;
  std::map<std::string, std::pair<std::vector<double>, std::string>> series;  // every scalar, for block averages
  std::function<void(const std::string&, std::uint64_t, double, double)> on_scalar;
  std::vector<Vec<D>> good_x, good_v;  // state at the start of the current step
  std::vector<IVec<D>> good_image;

  std::optional<CheckpointData> restored;  // set by restore(): run() goes on from there
  std::filesystem::path restored_from;
  std::uint64_t checkpoints = 0;
  std::string last_checkpoint;
  std::vector<FileLock> locks;  // the output and checkpoint files, from restore() or run() on
  std::string run_id;           // in the output and every checkpoint (modmd/run_files.hpp)
  DivergenceGuard divergence;

  explicit State(const Scene& sc) : scene(sc) {}
  void lock_files() {
    if (locks.empty()) locks = lock_run_files(scene.settings);
  }
  void setup_guard() {
    double sum_inv_mass = 0, shortest = std::numeric_limits<double>::infinity();
    for (double im : p.inv_mass) sum_inv_mass += im;
    for (int k = 0; k < D; ++k) shortest = std::min(shortest, box.length(k));
    divergence.setup(scene.settings, D, p.size(), sum_inv_mass, shortest, dt);
  }
  void scene_box(Box<D>& b, bool& b_set) const;
  std::optional<std::size_t> plan_initializers(Box<D>& b, bool& b_set);
  void check_box_and_particles(std::size_t n);
  void allocate_fields();
  void setup_components();
  void check_frame_fields();

  // ---- checkpoints ----
  template <class E>
  void save_component(CheckpointData& c, const E& e) const {
    auto& comp = c.components[base_label(*e.spec)];
    comp.plugin = e.spec->plugin->name;
    comp.rng = e.rng.state();
    e.obj->save_state(comp.state);
  }
  CheckpointData snapshot() const {
    CheckpointData c;
    c.dimension = D;
    c.step = step;
    c.time = time;
    c.scene = scene.resolved_toml;
    c.run_id = run_id;
    c.n = p.size();
    c.x.resize(c.n * D);
    c.v.resize(c.n * D);
    c.f.resize(c.n * D);
    for (std::size_t i = 0; i < c.n; ++i)
      for (int k = 0; k < D; ++k) {
        c.x[i * D + k] = p.x[i][k];
        c.v[i * D + k] = p.v[i][k];
        c.f[i * D + k] = p.f[i][k];
      }
    c.inv_mass = p.inv_mass;
    c.id = p.id;
    if (p.has_image()) {
      c.image.resize(c.n * D);
      for (std::size_t i = 0; i < c.n; ++i)
        for (int k = 0; k < D; ++k) c.image[i * D + k] = p.image[i][k];
    }
    for (const auto& name : p.field_names()) c.fields[name] = {p.field_components(name), p.field(name)};
    c.next_id = p.next_id();
    c.generation = p.generation();
    for (int k = 0; k < D; ++k) {
      c.box_lengths.push_back(box.length(k));
      c.box_periodic.push_back(box.periodic(k) ? 1 : 0);
    }
    c.evaluations = evaluations;
    c.builds = builds;
    c.final_step = final_step;
    c.potential_energy = potential.energy;
    c.virial = potential.virial;
    c.guard_energy = divergence.reference_energy;
    c.series = series;
    if (out) {
      c.output_file = out->path().string();
      c.output_lengths = out->rows();
    }
    if (finder) save_component(c, *finder);
    for (const auto& e : forces) save_component(c, e);
    if (integrator) save_component(c, *integrator);
    for (const auto& e : thermostats) save_component(c, e);
    for (const auto& e : analyzers) save_component(c, e);
    return c;
  }
  // A checkpoint file exists for every run with an output (for signals and failures);
  // scheduled checkpoints only with checkpoint_every or checkpoint_seconds.
  bool checkpointing() const { return !scene.settings.checkpoint_file.empty(); }
  bool checkpoints_scheduled() const {
    return checkpointing() && (scene.settings.checkpoint_every > 0 || scene.settings.checkpoint_seconds > 0);
  }
  // After a failure in step s: the particles as they were before it, with the components' state
  // as the failure left it (not exact: marked so), in <output>.failed.ckpt.h5, for inspection and
  // for a restart once the cause is fixed. Returns a note for the error message.
  std::string write_failure_checkpoint(std::uint64_t s) {
    if (!checkpointing() || good_x.size() != p.size() || s == 0) return "";
    std::string file = scene.settings.checkpoint_file;
    const std::string ext = ".ckpt.h5";
    if (file.size() > ext.size() && file.compare(file.size() - ext.size(), ext.size(), ext) == 0)
      file = file.substr(0, file.size() - ext.size()) + ".failed.ckpt.h5";
    else
      file += ".failed.h5";
    try {
      p.x = good_x;
      p.v = good_v;
      // No forces: keeping them would cost a third copy per step (24 bytes per particle); a
      // restart from a failure checkpoint computes them at its positions (restore()).
      std::fill(p.f.begin(), p.f.end(), Vec<D>{});
      if (p.has_image() && good_image.size() == p.size()) p.image = good_image;
      step = s - 1;
      time = static_cast<double>(s - 1) * dt;
      CheckpointData c = snapshot();
      c.exact = false;
      if (out) {
        try {
          out->flush(true);
        } catch (const std::exception&) {  // the output may be what failed: the checkpoint still can be written
        }
        c.output_lengths = out->rows();
      }
      write_checkpoint(file, c);
      std::string note = fmt::format("; the state before step {} is in {}", s, file);
      if (!last_checkpoint.empty()) note += fmt::format(" and the last checkpoint in {}", last_checkpoint);
      return note;
    } catch (const std::exception& e) {
      return fmt::format("; writing the failure checkpoint {} failed as well: {}", file, e.what());
    }
  }
  void write_checkpoint_now() {
    if (!checkpointing()) return;
    if (out) out->flush(true);  // the output rows the checkpoint records are on disk first
    CheckpointData c;
    try {
      c = snapshot();
    } catch (const std::exception& e) {
      throw RunError(fmt::format("step {}: saving the state for a checkpoint failed: {}", step, e.what()));
    }
    write_checkpoint(scene.settings.checkpoint_file, c);
    ++checkpoints;
    last_checkpoint = scene.settings.checkpoint_file;
  }

  template <class T>
  Entry<T> make(const ComponentSpec& spec) {
    Entry<T> e;
    e.spec = &spec;
    e.rng = Rng::derive(scene.settings.seed, base_label(spec));
    const Factory f = D == 2 ? spec.plugin->manifest->make2 : spec.plugin->manifest->make3;
    guard(spec, [&] {
      Component* c = f(spec.params);
      T* t = dynamic_cast<T*>(c);
      if (!t) {
        delete c;
        throw std::runtime_error(fmt::format("the plugin's factory returned an object that is not a {}",
                                             describe_kind(spec.kind)));
      }
      t->set_label(spec.label);
      e.obj.reset(t);
    });
    return e;
  }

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

  ForceContext<D> force_context() { return ForceContext<D>{p, box, finder ? &finder->obj->pairs() : nullptr, time, step}; }

  void update_neighbours() {
    if (!finder || pair_forces.empty()) return;  // a finder without pair forces has nothing to do
    if (!finder->obj->needs_rebuild(p, box)) return;
    wrap_positions();
    finder->obj->build(p, box);
    ++builds;
  }

  void wrap_positions() {
    const std::size_t n = p.size();
    if (p.has_image()) {
#pragma omp parallel for schedule(static) if (n >= parallel_min)
      for (std::size_t i = 0; i < n; ++i) box.wrap(p.x[i], p.image[i]);
    } else {
#pragma omp parallel for schedule(static) if (n >= parallel_min)
      for (std::size_t i = 0; i < n; ++i) {
        IVec<D> dummy{};
        box.wrap(p.x[i], dummy);
      }
    }
  }

  void compute_forces(Stage stage) {
    const auto t0 = Clock::now();
    update_neighbours();
    const auto t1 = Clock::now();
    neighbour_seconds += std::chrono::duration<double>(t1 - t0).count();
    parallel_fill(p.f, Vec<D>{});
    ForceRequest req = stage == Stage::Final ? request : ForceRequest{};
    req.final_stage = stage == Stage::Final;
    if (req.per_particle_energy) {
      auto& e = p.field(fields::energy);
      std::fill(e.begin(), e.end(), 0.0);
    }
    auto ctx = force_context();
    ForceResult r;
    for (auto& f : forces) {
      try {
        if (req.final_stage && f.obj->has_history()) f.obj->accept_and_compute(ctx, req, r);
        else f.obj->compute(ctx, req, r);
      } catch (const RunError&) {
        throw;
      } catch (const std::exception& e) {
        throw RunError(fmt::format("step {}: {} failed: {}", step, f.spec->label, e.what()));
      }
    }
    ++evaluations;
    force_seconds += std::chrono::duration<double>(Clock::now() - t1).count();
    if (req.final_stage) {
      potential = r;
      final_step = step;
    }
  }

  // ---- sampling schedule ----
  bool trajectory_due(std::uint64_t s) const {
    return out && scene.settings.trajectory_every > 0 && s % scene.settings.trajectory_every == 0;
  }
  ForceRequest request_for(std::uint64_t s) const {
    ForceRequest r;
    for (const auto& a : analyzers) {
      if (s % a.spec->every != 0) continue;
      const auto req = a.obj->requirements();
      r.energy |= req.energy;
      r.virial |= req.virial;
      r.per_particle_energy |= req.per_particle_energy;
      for (const auto& t : thermostats) {  // their conserved quantities are sampled beside the analyzers
        const auto tr = t.obj->requirements();
        r.energy |= tr.energy;
        r.virial |= tr.virial;
      }
    }
    return r;
  }
  bool any_sample(std::uint64_t s) const {
    if (trajectory_due(s)) return true;
    for (const auto& a : analyzers)
      if (s % a.spec->every == 0) return true;
    return false;
  }

  struct Sink : ObservableSink {
    State& st;
    explicit Sink(State& s) : st(s) {}
    void scalar(const std::string& name, double value, const std::string& unit) override {
      st.last[name] = value;
      auto& ser = st.series[name];
      ser.first.push_back(value);
      if (ser.second.empty()) ser.second = unit;
      if (st.on_scalar) st.on_scalar(name, st.step, st.time, value);
      if (st.out) st.out->scalar(name, st.step, st.time, value, unit);
    }
    void vector(const std::string& name, std::span<const double> v, const std::string& unit) override {
      if (st.out) st.out->vector(name, st.step, st.time, v, unit);
    }
  };

  void sample(std::uint64_t s) {
    bool wrote = false;
    Sink sink(*this);
    for (auto& a : analyzers) {
      if (s % a.spec->every != 0) continue;
      const auto req = a.obj->requirements();
      if (req.energy && !std::isfinite(potential.energy))
        throw RunError(fmt::format("step {}: non-finite potential energy{}", s, culprit_energy()));
      SampleContext<D> ctx{p, box, s, time, potential, const_forces};
      try {
        a.obj->sample(ctx, sink);
      } catch (const std::exception& e) {
        throw RunError(fmt::format("step {}: {} failed: {}", s, a.spec->label, e.what()));
      }
      wrote = true;
    }
    if (wrote) {  // the thermostats' conserved quantities beside the analyzers' samples
      SampleContext<D> ctx{p, box, s, time, potential, const_forces};
      for (auto& t : thermostats) t.obj->sample_state(ctx, sink);
    }
    if (trajectory_due(s)) {
      write_frame(s, time);
      wrote = true;
    }
    // With checkpoints the output is flushed only with them (and its metadata is never evicted
    // in between, H5mdWriter): the file on disk then always is the consistent state of the last
    // checkpoint, whatever happens to the process. Without checkpoints, after every sample.
    if (wrote && out && !checkpoints_scheduled()) out->flush();
  }

  std::vector<std::uint32_t> id_order() const {
    std::vector<std::uint32_t> o(p.size());
    std::iota(o.begin(), o.end(), 0u);
    std::sort(o.begin(), o.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
    return o;
  }

  // Writes wrapped positions with image counters, in id order. The state itself is not wrapped
  // here: between neighbour-list builds positions must not jump by a box length (PairList).
  void write_frame(std::uint64_t s, double t) {
    const auto order = id_order();
    const std::size_t n = p.size();
    std::vector<double> x(n * D), v, rad;
    std::vector<std::int32_t> img(p.has_image() ? n * D : 0);
    std::vector<std::int64_t> ids(n);
    for (std::size_t r = 0; r < n; ++r) {
      const auto i = order[r];
      Vec<D> xi = p.x[i];
      IVec<D> im = p.has_image() ? p.image[i] : IVec<D>{};
      box.wrap(xi, im);
      for (int k = 0; k < D; ++k) x[r * D + k] = xi[k];
      if (p.has_image())
        for (int k = 0; k < D; ++k) img[r * D + k] = im[k];
      ids[r] = p.id[i];
    }
    if (scene.settings.write_velocities) {
      v.resize(n * D);
      for (std::size_t r = 0; r < n; ++r)
        for (int k = 0; k < D; ++k) v[r * D + k] = p.v[order[r]][k];
    }
    if (p.has_field(fields::radius)) {
      const auto& R = p.field(fields::radius);
      rad.resize(n);
      for (std::size_t r = 0; r < n; ++r) rad[r] = R[order[r]];
    }
    std::vector<std::vector<double>> extra;
    for (const auto& name : scene.settings.frame_fields) {
      const auto& F = p.field(name);
      const std::size_t c = static_cast<std::size_t>(p.field_components(name));
      auto& e = extra.emplace_back(n);
      for (std::size_t r = 0; r < n; ++r) e[r] = F[order[r] * c];
    }
    std::vector<double> edges(box.lengths().begin(), box.lengths().end());
    H5mdWriter::Frame f{s, t, n, x.data()};
    for (std::size_t k = 0; k < extra.size(); ++k) f.fields.emplace_back(scene.settings.frame_fields[k], extra[k].data());
    f.velocity = v.empty() ? nullptr : v.data();
    f.image = img.empty() ? nullptr : img.data();
    f.id = ids.data();
    f.radius = rad.empty() ? nullptr : rad.data();
    // The writer has a box/edges time series only for a time-dependent box (trajectory_every > 0);
    // otherwise /particles/all/box/edges is a static dataset and must not be appended to.
    f.box_edges = scene.settings.trajectory_every > 0 ? edges.data() : nullptr;
    out->write_frame(f);
  }

  // ---- non-finite values and the divergence guard ----
  // One pass over x, v and f after every step (one parallel region): whether all are finite,
  // and the sum of v^2 for the guard's temperature.
  struct Scan {
    bool finite;
    double sum_v2;
  };
  static Scan scan(const std::vector<Vec<D>>& x, const std::vector<Vec<D>>& v, const std::vector<Vec<D>>& f) {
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
  std::string culprit_energy() {
    for (auto& f : forces) {
      ForceRequest req;
      req.energy = true;
      ForceResult r;
      std::vector<Vec<D>> keep = p.f;
      auto ctx = force_context();
      f.obj->compute(ctx, req, r);
      p.f = keep;
      if (!std::isfinite(r.energy)) return fmt::format(" from {}", f.spec->label);
    }
    return "";
  }
  void check_state(std::uint64_t s) {
    const Scan sc = scan(p.x, p.v, p.f);
    if (!sc.finite) fail_with_last_good(s, non_finite_culprit());
    if (!divergence.temperature_within(sc.sum_v2)) fail_with_last_good(s, divergence.temperature_failure(sc.sum_v2));
  }
  // The guard on the total energy, on a step whose final evaluation computed it.
  void check_energy(std::uint64_t s) {
    if (!divergence.watches_energy() || final_step != s || !request.energy) return;
    double two_k = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.inv_mass[i] > 0) two_k += dot<D>(p.v[i], p.v[i]) / p.inv_mass[i];
    const std::string what = divergence.energy_failure((0.5 * two_k + potential.energy) / static_cast<double>(p.size()));
    if (!what.empty()) fail_with_last_good(s, what);
  }
  std::string non_finite_culprit() {
    std::string what;
    for (std::size_t i = 0; i < p.size() && what.empty(); ++i) {
      for (int k = 0; k < D; ++k) {
        if (!std::isfinite(p.f[i][k])) {
          // Which force? Evaluate each one alone at the current positions.
          std::string who = "a force";
          for (auto& f : forces) {
            std::fill(p.f.begin(), p.f.end(), Vec<D>{});
            ForceResult r;
            auto ctx = force_context();
            f.obj->compute(ctx, ForceRequest{}, r);
            if (!std::isfinite(p.f[i][0] + p.f[i][D - 1] + (D == 3 ? p.f[i][1] : 0.0))) {
              who = f.spec->label;
              break;
            }
          }
          what = fmt::format("non-finite force on particle id {} from {}", p.id[i], who);
          break;
        }
        if (!std::isfinite(p.x[i][k]) || !std::isfinite(p.v[i][k])) {
          what = fmt::format("non-finite {} of particle id {} after {}{}", std::isfinite(p.x[i][k]) ? "velocity" : "position",
                             p.id[i], integrator ? integrator->spec->label : std::string("the integrator"),
                             thermostats.empty() ? std::string() : " and " + thermostats.back().spec->label);
          break;
        }
      }
    }
    return what;
  }
  [[noreturn]] void fail_with_last_good(std::uint64_t s, const std::string& what) {
    std::string saved;
    if (out && !good_x.empty()) {
      if (!trajectory_due(s - 1)) {  // else step s - 1 is in the trajectory already: no second frame
        p.x = good_x;
        p.v = good_v;
        if (p.has_image()) p.image = good_image;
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
};

template <int D>
Simulation<D>::Simulation(const Scene& scene) : s_(std::make_unique<State>(scene)) {
  auto& st = *s_;
  st.threads = resolve_threads(st.scene.settings.threads);
  for (const auto& spec : st.scene.components) {  // the copy: specs must outlive the caller's scene
    switch (spec.kind) {
      case Kind::Initializer: st.inits.push_back(st.template make<Initializer<D>>(spec)); break;
      case Kind::NeighbourFinder: st.finder = st.template make<NeighbourFinder<D>>(spec); break;
      case Kind::Force: st.forces.push_back(st.template make<Force<D>>(spec)); break;
      case Kind::Integrator: st.integrator = st.template make<Integrator<D>>(spec); break;
      case Kind::Thermostat: st.thermostats.push_back(st.template make<Thermostat<D>>(spec)); break;
      case Kind::Analyzer: st.analyzers.push_back(st.template make<Analyzer<D>>(spec)); break;
    }
  }
  if (!st.diags.empty()) throw SceneError(st.diags);
}

template <int D>
Simulation<D>::~Simulation() = default;

template <int D>
void Simulation<D>::State::allocate_fields() {
  const auto& S = scene.settings;
  // Fields: allocate what anybody provides or reads, before the initializers fill them.
  std::set<std::string> provided, needed;
  bool need_image = S.trajectory_every > 0 && !S.output_file.empty();
  std::vector<std::pair<const ComponentSpec*, Requirements>> reqs;
  auto collect = [&](const ComponentSpec* spec, const Component* c) {
    if (!c) return;
    auto r = c->requirements();
    for (const auto& f : r.provides) provided.insert(f);
    for (const auto& f : r.fields) needed.insert(f);
    need_image |= r.image;
    need_energy_field |= r.per_particle_energy;
    reqs.emplace_back(spec, r);
  };
  for (auto& e : inits) collect(e.spec, e.obj.get());
  if (finder) collect(finder->spec, finder->obj.get());
  for (auto& e : forces) collect(e.spec, e.obj.get());
  if (integrator) collect(integrator->spec, integrator->obj.get());
  for (auto& e : thermostats) collect(e.spec, e.obj.get());
  for (auto& e : analyzers) collect(e.spec, e.obj.get());
  for (const auto& [spec, r] : reqs)
    for (const auto& f : r.fields)
      if (!provided.count(f) && f != fields::energy)
        diags.push_back({spec->where, fmt::format("{} needs the per-particle field '{}', which no initializer "
                                                  "provides",
                                                  spec->label, f)});
  for (const auto& f : provided) p.enable_field(f);
  if (need_energy_field) p.enable_field(fields::energy);
  if (need_image) p.enable_image();
  if (!diags.empty()) throw SceneError(diags);
}

template <int D>
void Simulation<D>::State::setup_components() {
  dt = integrator ? integrator->obj->dt() : 0.0;
  const Threads run_threads{threads, scene.settings.balance_measured};
  auto setup_ctx = [&](auto& e) { return SetupContext<D>{p, box, e.rng, dt, run_threads}; };
  // Forces first: a pair force may know its cutoff only from the particles (radii).
  for (auto& e : forces) {
    auto ctx = setup_ctx(e);
    guard(*e.spec, [&] { e.obj->setup(ctx); });
  }
  if (!diags.empty()) throw SceneError(diags);
  // Pair forces and the neighbour finder.
  double cutoff = 0;
  for (auto& e : forces) {
    const double rc = e.obj->cutoff();
    if (rc > 0) {
      cutoff = std::max(cutoff, rc);
      pair_forces.push_back(e.obj.get());
      if (!finder)
        diags.push_back({e.spec->where, fmt::format("{} is a pair force (cutoff {}) and needs a [neighbours] "
                                                    "section, e.g. plugin = \"cell-list\"",
                                                    e.spec->label, rc)});
    }
    if (e.obj->has_history()) history_forces.push_back(e.obj.get());
    const_forces.push_back(e.obj.get());
  }
  if (!diags.empty()) throw SceneError(diags);
  if (finder) {
    auto& e = *finder;
    auto ctx = setup_ctx(e);
    double radius = 0;
    guard(*e.spec, [&] { radius = e.obj->setup(ctx, cutoff > 0 ? cutoff : 0.0); });
    const double need = 2.0 * radius;  // the minimum image must be unique
    for (int k = 0; k < D; ++k)
      if (box.periodic(k) && box.length(k) < need)
        diags.push_back({e.spec->where,
                         fmt::format("{}: the periodic box is {} long along axis {}, shorter than twice the list "
                                     "radius ({}); use a larger box or a smaller cutoff/skin",
                                     e.spec->label, box.length(k), "xyz"[k], need)});
  }
  if (integrator) {
    auto ctx = setup_ctx(*integrator);
    guard(*integrator->spec, [&] { integrator->obj->setup(ctx); });
  }
  for (auto& e : thermostats) {
    auto ctx = setup_ctx(e);
    guard(*e.spec, [&] { e.obj->setup(ctx); });
  }
  for (auto& e : analyzers) {
    auto ctx = setup_ctx(e);
    guard(*e.spec, [&] { e.obj->setup(ctx); });
  }
  if (scene.settings.max_energy_drift > 0 &&
      std::none_of(analyzers.begin(), analyzers.end(), [](const auto& a) { return a.obj->requirements().energy; }))
    diags.push_back({scene.source, "[run] max_energy_drift is checked on the steps where an analyzer samples the "
                                   "energy, and no analyzer does: add one (e.g. plugin = \"thermo\") or remove the key"});
  if (!diags.empty()) throw SceneError(diags);
}

template <int D>
void Simulation<D>::State::check_frame_fields() {
  for (const auto& name : scene.settings.frame_fields) {
    if (name == fields::radius || !p.has_field(name) || p.field_components(name) != 1) {
      std::string known;
      for (const auto& f : p.field_names())
        if (f != fields::radius && p.field_components(f) == 1) known += (known.empty() ? "" : ", ") + f;
      diags.push_back({scene.source, fmt::format("[output] fields: '{}' is not a per-particle field of this scene{}; "
                                                 "fields here: {}",
                                                 name, name == fields::radius ? " to add (the radius is always written)" : "",
                                                 known.empty() ? "none" : known)});
    }
  }
  if (!diags.empty()) throw SceneError(diags);
}

// The [box] section, when the scene has one.
template <int D>
void Simulation<D>::State::scene_box(Box<D>& b, bool& b_set) const {
  const auto& S = scene.settings;
  if (!S.box_lengths) return;
  Vec<D> L;
  std::array<bool, D> per;
  for (int k = 0; k < D; ++k) {
    L[k] = (*S.box_lengths)[k];
    per[k] = S.box_periodic[k];
  }
  b.set(L, per);
  b_set = true;
}

// Every initializer's plan in scene order: the number of particles they would create, with the
// box they would set in b; std::nullopt when one of them cannot plan.
template <int D>
std::optional<std::size_t> Simulation<D>::State::plan_initializers(Box<D>& b, bool& b_set) {
  std::size_t n = 0;
  for (auto& e : inits) {
    PlanContext<D> ctx{b, b_set, n};
    std::optional<std::size_t> more;
    guard(*e.spec, [&] { more = e.obj->plan(ctx); });
    if (!diags.empty()) throw SceneError(diags);
    if (!more) return std::nullopt;
    n += *more;
  }
  return n;
}

template <int D>
void Simulation<D>::State::check_box_and_particles(std::size_t n) {
  if (!box_set || !box.valid())
    diags.push_back({scene.source, "no box: add a [box] section with lengths, or an initializer that sets "
                                   "the box (lattice, random, from-file)"});
  if (n == 0) diags.push_back({scene.source, "the scene has no particles: add an [[init]] that creates them"});
  if (!diags.empty()) throw SceneError(diags);
}

template <int D>
void Simulation<D>::initialize() {
  auto& st = *s_;
  st.scene_box(st.box, st.box_set);
  st.allocate_fields();
  for (auto& e : st.inits) {
    InitContext<D> ctx{st.p, st.box, st.box_set, e.rng};
    st.guard(*e.spec, [&] { e.obj->apply(ctx); });
    if (!st.diags.empty()) throw SceneError(st.diags);
  }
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
void Simulation<D>::restore(const std::filesystem::path& file) {
  auto& st = *s_;
  st.lock_files();
  CheckpointData c = read_checkpoint(file);
  const bool appends = records_output(c, st.scene.settings.output_file);
  if (appends) check_checkpoint_belongs(c, file, st.scene.settings.output_file);
  else if (c.legacy)
    std::fprintf(stderr,
                 "modmd: warning: %s is a checkpoint of an older modmd (format version 1, without checksums): damage "
                 "to it cannot be detected\n",
                 file.c_str());
  // (nothing is written before run(): whatever does not fit refuses the restart)
  auto bad = [&](const std::string& what) { throw Refusal(fmt::format("{}: {}", file.string(), what)); };
  if (c.dimension != D) bad(fmt::format("is a {}D checkpoint, the scene is {}D", c.dimension, D));
  if (!c.exact)
    std::fprintf(stderr,
                 "modmd: warning: %s was written after a failure: the particles are those before the failing step, "
                 "the components' internal state is the one the failure left; the continued run is not the one "
                 "the failed run would have made\n",
                 file.c_str());
  // The same components, in the same places, with the same plugins.
  std::set<std::string> seen;
  for (const auto& spec : st.scene.components) {
    if (spec.kind == Kind::Initializer) continue;
    const std::string lab = base_label(spec);
    seen.insert(lab);
    auto it = c.components.find(lab);
    if (it == c.components.end())
      bad(fmt::format("has no state for {}: the scene's components differ from the run that wrote the checkpoint",
                      spec.label));
    if (it->second.plugin != spec.plugin->name)
      bad(fmt::format("{} was plugin '{}' in the run that wrote the checkpoint, the scene says '{}'", lab,
                      it->second.plugin, spec.plugin->name));
  }
  for (const auto& [lab, comp] : c.components)
    if (!seen.count(lab))
      bad(fmt::format("holds {} ({}), which the scene does not have", lab, comp.plugin));

  Vec<D> L;
  std::array<bool, D> per;
  for (int k = 0; k < D; ++k) {
    L[k] = c.box_lengths[k];
    per[k] = c.box_periodic[k] != 0;
  }
  st.box.set(L, per);
  st.box_set = true;
  st.allocate_fields();
  auto& P = st.p;
  P.clear();
  P.resize(c.n);
  for (std::size_t i = 0; i < c.n; ++i)
    for (int k = 0; k < D; ++k) {
      P.x[i][k] = c.x[i * D + k];
      P.v[i][k] = c.v[i * D + k];
      P.f[i][k] = c.f[i * D + k];
    }
  P.inv_mass = c.inv_mass;
  P.id = c.id;
  P.set_next_id(c.next_id);
  if (P.has_image()) {
    if (c.image.empty()) bad("was written without image counters, which this scene needs");
    for (std::size_t i = 0; i < c.n; ++i)
      for (int k = 0; k < D; ++k) P.image[i][k] = c.image[i * D + k];
  }
  for (const auto& name : P.field_names()) {
    auto it = c.fields.find(name);
    if (it == c.fields.end() || it->second.first != P.field_components(name) ||
        it->second.second.size() != P.field(name).size())
      bad(fmt::format("has no per-particle field '{}' of the right size", name));
    P.field(name) = it->second.second;
  }
  st.setup_components();
  auto load = [&](auto& e) {
    auto& comp = c.components.at(base_label(*e.spec));
    e.rng.set_state(comp.rng);
    try {
      e.obj->load_state(comp.state);
    } catch (const std::exception& ex) {
      bad(fmt::format("restoring {}: {}", e.spec->label, ex.what()));
    }
  };
  if (st.finder) load(*st.finder);
  for (auto& e : st.forces) load(e);
  if (st.integrator) load(*st.integrator);
  for (auto& e : st.thermostats) load(e);
  for (auto& e : st.analyzers) load(e);
  P.restore_generation(c.generation);
  st.step = c.step;
  st.time = c.time;
  st.evaluations = c.evaluations;
  st.builds = c.builds;
  st.final_step = c.final_step;
  st.potential.energy = c.potential_energy;
  st.potential.virial = c.virial;
  st.series = c.series;
  for (const auto& [name, ser] : st.series)
    if (!ser.first.empty()) st.last[name] = ser.first.back();
  st.divergence.reference_energy = c.guard_energy;
  if (appends) st.run_id = c.run_id;
  st.restored = std::move(c);
  st.restored_from = file;
}

template <int D>
RunSummary Simulation<D>::run(const RunOptions& opts) {
  auto& st = *s_;
  const auto& S = st.scene.settings;
  st.on_scalar = opts.on_scalar;
  const bool resumed = st.restored.has_value();
  st.lock_files();
  const bool append = resumed && records_output(*st.restored, S.output_file);
  if (append) {
    st.out = std::make_unique<H5mdWriter>(S.output_file, D, st.restored->output_lengths);
  } else {
    // A new run (also a restart into another output, e.g. when the old one was damaged by a full
    // disk: it then holds the steps after the checkpoint).
    check_new_run_files(S, opts.overwrite);
    st.run_id = new_run_id();
    if (!S.output_file.empty()) {
      std::vector<double> edges(st.box.lengths().begin(), st.box.lengths().end());
      std::vector<bool> periodic(st.box.periodic().begin(), st.box.periodic().end());  // as initialized
      st.out = std::make_unique<H5mdWriter>(S.output_file, D, S.author, st.scene.resolved_toml, periodic,
                                            S.trajectory_every > 0, edges, st.run_id);
    }
  }
  st.setup_guard();
  std::uint64_t first = 1;
  if (resumed) {
    first = st.step + 1;
    // a failure checkpoint holds no forces: they are computed at its state (no sampling: the
    // failed run's output has step st.step already)
    if (!st.restored->exact) {
      st.request = ForceRequest{};
      st.compute_forces(Stage::Final);
    }
    st.restored.reset();  // the particle arrays are in place; free the copy
  } else {
    // Step 0: forces (and on request energy/virial) at the initial state, then sampling.
    st.step = 0;
    st.time = 0;
    st.request = st.request_for(0);
    st.compute_forces(Stage::Final);
    st.check_state(0);
    st.check_energy(0);
    st.sample(0);
  }

  struct Eval : ForceEvaluator<D> {
    State& st;
    explicit Eval(State& s) : st(s) {}
    void evaluate(Stage stage) override { st.compute_forces(stage); }
    std::uint64_t evaluations() const override { return st.evaluations; }
  } eval(st);

  // The per-step copies of the state get their memory now, not in the first timed step.
  resize_large(st.good_x, st.p.size());  // huge pages for large systems (modmd/memory.hpp)
  resize_large(st.good_v, st.p.size());
  if (st.p.has_image()) st.good_image.resize(st.p.size());
  const bool tty = opts.progress && isatty(STDERR_FILENO);
  if (opts.on_step) opts.on_step(first - 1);
  const double neighbour_before = st.neighbour_seconds, force_before = st.force_seconds;
  const auto t0 = Clock::now();
  auto last_print = t0, last_checkpoint = t0;
  bool interrupted = false;
  std::vector<std::uint32_t> order;
  for (std::uint64_t s = first; s <= S.steps; ++s) {
    try {
      if (st.finder && !st.pair_forces.empty() && st.finder->obj->sort_due()) {  // between steps only
        st.finder->obj->sort_order(st.p, order);
        if (order.size() == st.p.size()) st.p.reorder(order);
        std::vector<std::uint32_t>().swap(order);  // (4 bytes per particle, only needed here)
      }
      parallel_copy2(st.good_x, st.p.x, st.good_v, st.p.v);
      if (st.p.has_image()) parallel_copy(st.good_image, st.p.image);
      const bool sampled = st.any_sample(s);
      st.request = sampled ? st.request_for(s) : ForceRequest{};
      st.step = s;
      StepContext<D> ctx{st.p, st.box, eval, st.time, s};
      try {
        st.integrator->obj->step(ctx);
      } catch (const RunError&) {
        throw;
      } catch (const std::exception& e) {
        throw RunError(fmt::format("step {}: {} failed: {}", s, st.integrator->spec->label, e.what()));
      }
      st.time = static_cast<double>(s) * st.dt;
      for (auto& t : st.thermostats) {
        ThermostatContext<D> tc{st.p, st.box, st.time, st.dt, s};
        try {
          t.obj->apply(tc);
        } catch (const std::exception& e) {
          throw RunError(fmt::format("step {}: {} failed: {}", s, t.spec->label, e.what()));
        }
      }
      st.check_state(s);
      if (sampled) {
        const ForceRequest r = st.request;
        if (st.final_step != s && (r.energy || r.virial || r.per_particle_energy)) st.compute_forces(Stage::Final);
        st.check_energy(s);
        st.sample(s);
      }
      if (opts.on_step) opts.on_step(s);
      // Checkpoints at the end of a step: on schedule, on request (SIGUSR1), and before stopping.
      if (opts.stop && *opts.stop) {
        st.write_checkpoint_now();
        interrupted = s < S.steps;
        if (interrupted) break;
      }
      const auto now = Clock::now();
      bool due = (S.checkpoint_every > 0 && s % S.checkpoint_every == 0) ||
                 (S.checkpoint_seconds > 0 && std::chrono::duration<double>(now - last_checkpoint).count() >= S.checkpoint_seconds);
      if (opts.checkpoint && *opts.checkpoint) {
        *opts.checkpoint = 0;
        due = true;
      }
      if (due && s < S.steps) {  // the last step's checkpoint is written below
        st.write_checkpoint_now();
        last_checkpoint = now;
      }
      if (tty) {
        if (now - last_print > std::chrono::milliseconds(500) || s == S.steps) {
          const double el = std::chrono::duration<double>(now - t0).count();
          const double rate = static_cast<double>(s - first + 1) / std::max(el, 1e-9);
          std::fprintf(stderr, "\rstep %llu/%llu  %.0f steps/s  ETA %.0f s   ", (unsigned long long)s,
                       (unsigned long long)S.steps, rate, static_cast<double>(S.steps - s) / rate);
          std::fflush(stderr);
          last_print = now;
        }
      }
    } catch (const RunError& e) {
      throw RunError(e.what() + st.write_failure_checkpoint(s));
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (tty) std::fprintf(stderr, "\n");
  RunSummary sum;
  if (!interrupted) {
    // The final state, before the analyzers' finish(): a continued run (more steps) starts here.
    if (S.checkpoint_every > 0 || S.checkpoint_seconds > 0 || (opts.stop && *opts.stop)) st.write_checkpoint_now();
    typename State::Sink sink(st);
    for (auto& a : st.analyzers) {
      try {
        a.obj->finish(sink);
      } catch (const RunError&) {
        throw;
      } catch (const std::exception& e) {
        throw RunError(fmt::format("after step {}: {} failed at the end of the run: {}", st.step, a.spec->label,
                                   e.what()));
      }
    }
    for (const auto& [name, ser] : st.series) {  // /observables/<name>/{mean,error} (docs/pipeline.md)
      const BlockEstimate b = block_average(ser.first);
      sum.averages[name] = b;
      if (st.out) st.out->summary(name, b.mean, b.error, b.block, ser.second);
    }
    if (st.out) st.out->mark_complete();
  }
  if (st.out) {
    st.out->flush();
    st.out.reset();
  }
  st.locks.clear();
  sum.interrupted = interrupted;
  sum.first_step = first;
  sum.checkpoints = st.checkpoints;
  sum.last_checkpoint = st.last_checkpoint;
  sum.steps = interrupted ? st.step : S.steps;
  sum.seconds = seconds;
  sum.force_evaluations = st.evaluations;
  sum.neighbour_builds = st.builds;
  sum.neighbour_seconds = st.neighbour_seconds;
  sum.force_seconds = st.force_seconds;
  sum.loop_neighbour_seconds = st.neighbour_seconds - neighbour_before;
  sum.loop_force_seconds = st.force_seconds - force_before;
  sum.particles = st.p.size();
  sum.threads = st.threads;
  sum.last = st.last;
  return sum;
}

template <int D>
ForceResult Simulation<D>::evaluate(bool energy, bool virial) {
  auto& st = *s_;
  st.update_neighbours();
  std::fill(st.p.f.begin(), st.p.f.end(), Vec<D>{});
  ForceRequest req;
  req.energy = energy;
  req.virial = virial;
  ForceResult r;
  auto ctx = st.force_context();
  for (auto& f : st.forces) f.obj->compute(ctx, req, r);
  return r;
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
  return s_->finder ? &s_->finder->obj->pairs() : nullptr;
}

template class Simulation<2>;
template class Simulation<3>;

RunSummary run_scene(const Scene& scene, const RunOptions& opts, const std::filesystem::path& restart) {
  auto go = [&](auto& sim) {
    if (restart.empty()) sim.initialize();
    else sim.restore(restart);
    return sim.run(opts);
  };
  if (scene.settings.dimension == 2) {
    Simulation<2> sim(scene);
    return go(sim);
  }
  Simulation<3> sim(scene);
  return go(sim);
}

}  // namespace modmd
