// Wiring the scene: instantiating its components, checking their combination (fields, pair
// forces and the neighbour finder, the box), and their setup before step 0.
#include <algorithm>
#include <limits>
#include <set>

#include "simulation_state.hpp"

namespace modmd {

template <int D>
Simulation<D>::State::State(const Scene& sc)
    : scene(sc),
      trajectory_schedule(Schedule::every_steps(sc.settings.trajectory_every)),
      checkpoint_schedule(Schedule::every_steps(sc.settings.checkpoint_every)
                              .or_every_seconds(sc.settings.checkpoint_seconds)) {}

template <int D>
template <class T>
ComponentEntry<T> Simulation<D>::State::make(const ComponentSpec& spec) {
  ComponentEntry<T> e;
  e.spec = &spec;
  e.rng = Rng::derive(scene.settings.seed, base_label(spec));
  const Factory f = D == 2 ? spec.plugin->manifest->make2 : spec.plugin->manifest->make3;
  guard(spec, [&] {
    Component* c = f(spec.params);
    T* t = dynamic_cast<T*>(c);
    if (!t) {
      delete c;
      throw std::runtime_error(
          fmt::format("the plugin's factory returned an object that is not a {}", describe_kind(spec.kind)));
    }
    t->set_label(spec.label);
    e.obj.reset(t);
  });
  return e;
}

template <int D>
void Simulation<D>::State::instantiate_components() {
  for (const auto& spec : scene.components) {  // the copy: specs must outlive the caller's scene
    switch (spec.kind) {
      case Kind::Initializer: parts.inits.push_back(make<Initializer<D>>(spec)); break;
      case Kind::NeighbourFinder: parts.finder = make<NeighbourFinder<D>>(spec); break;
      case Kind::Force: parts.forces.push_back(make<Force<D>>(spec)); break;
      case Kind::Integrator: parts.integrator = make<Integrator<D>>(spec); break;
      case Kind::Thermostat: parts.thermostats.push_back(make<Thermostat<D>>(spec)); break;
      case Kind::Analyzer: {
        AnalyzerEntry<D> a;
        static_cast<ComponentEntry<Analyzer<D>>&>(a) = make<Analyzer<D>>(spec);
        a.schedule = Schedule::every_steps(spec.every);
        parts.analyzers.push_back(std::move(a));
        break;
      }
    }
  }
  throw_if_diagnosed();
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
  for (auto& e : parts.inits) {
    PlanContext<D> ctx{b, b_set, n};
    std::optional<std::size_t> more;
    guard(*e.spec, [&] { more = e.obj->plan(ctx); });
    throw_if_diagnosed();
    if (!more) return std::nullopt;
    n += *more;
  }
  return n;
}

template <int D>
void Simulation<D>::State::run_initializers() {
  for (auto& e : parts.inits) {
    InitContext<D> ctx{p, box, box_set, e.rng};
    guard(*e.spec, [&] { e.obj->apply(ctx); });
    throw_if_diagnosed();
  }
}

template <int D>
void Simulation<D>::State::check_box_and_particles(std::size_t n) {
  if (!box_set || !box.valid())
    diags.push_back({scene.source, "no box: add a [box] section with lengths, or an initializer that sets "
                                   "the box (lattice, random, from-file)"});
  if (n == 0) diags.push_back({scene.source, "the scene has no particles: add an [[init]] that creates them"});
  throw_if_diagnosed();
}

// Fields: allocates what anybody provides or reads, before the initializers fill them.
template <int D>
void Simulation<D>::State::allocate_fields() {
  const auto& S = scene.settings;
  std::set<std::string> provided, needed;
  bool need_image = S.trajectory_every > 0 && !S.output_file.empty();
  bool need_energy_field = false;
  std::vector<std::pair<const ComponentSpec*, Requirements>> reqs;
  auto collect = [&](const auto& e) {
    if (!e.obj) return;
    auto r = e.obj->requirements();
    for (const auto& f : r.provides) provided.insert(f);
    for (const auto& f : r.fields) needed.insert(f);
    need_image |= r.image;
    need_energy_field |= r.per_particle_energy;
    reqs.emplace_back(e.spec, r);
  };
  for (const auto& e : parts.inits) collect(e);
  parts.for_each_stepping(collect);
  for (const auto& [spec, r] : reqs)
    for (const auto& f : r.fields)
      if (!provided.count(f) && f != fields::energy)
        diags.push_back({spec->where, fmt::format("{} needs the per-particle field '{}', which no initializer "
                                                  "provides",
                                                  spec->label, f)});
  for (const auto& f : provided) p.enable_field(f, fields::components_of<D>(f));
  if (need_energy_field) p.enable_field(fields::energy);
  if (need_image) p.enable_image();
  throw_if_diagnosed();
}

template <int D>
void Simulation<D>::State::setup_components() {
  dt = parts.integrator ? parts.integrator->obj->dt() : 0.0;
  const Threads run_threads{threads, scene.settings.balance_measured};
  setup_forces(run_threads);
  double cutoff = 0;
  for (auto& e : parts.forces) {
    const double rc = e.obj->cutoff();
    if (rc > 0) {
      cutoff = std::max(cutoff, rc);
      parts.has_pair_forces = true;
      if (!parts.finder)
        diags.push_back({e.spec->where, fmt::format("{} is a pair force (cutoff {}) and needs a [neighbours] "
                                                    "section, e.g. plugin = \"cell-list\"",
                                                    e.spec->label, rc)});
    }
    parts.const_forces.push_back(e.obj.get());
  }
  throw_if_diagnosed();
  if (parts.finder) setup_finder(run_threads, cutoff);
  auto setup = [&](auto& e) {
    SetupContext<D> ctx{p, box, e.rng, dt, run_threads};
    guard(*e.spec, [&] { e.obj->setup(ctx); });
  };
  if (parts.integrator) setup(*parts.integrator);
  for (auto& e : parts.thermostats) setup(e);
  for (auto& e : parts.analyzers) setup(e);
  check_energy_drift_has_sampler();
  throw_if_diagnosed();
}

// Forces first: a pair force may know its cutoff only from the particles (radii).
template <int D>
void Simulation<D>::State::setup_forces(const Threads& run_threads) {
  for (auto& e : parts.forces) {
    SetupContext<D> ctx{p, box, e.rng, dt, run_threads};
    guard(*e.spec, [&] { e.obj->setup(ctx); });
  }
  throw_if_diagnosed();
}

template <int D>
void Simulation<D>::State::setup_finder(const Threads& run_threads, double cutoff) {
  auto& e = *parts.finder;
  SetupContext<D> ctx{p, box, e.rng, dt, run_threads};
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

template <int D>
void Simulation<D>::State::check_energy_drift_has_sampler() {
  const auto& A = parts.analyzers;
  if (scene.settings.max_energy_drift > 0 &&
      std::none_of(A.begin(), A.end(), [](const auto& a) { return a.obj->requirements().energy; }))
    diags.push_back({scene.source, "[run] max_energy_drift is checked on the steps where an analyzer samples the "
                                   "energy, and no analyzer does: add one (e.g. plugin = \"thermo\") or remove the key"});
}

template <int D>
void Simulation<D>::State::check_frame_fields() {
  for (const auto& name : scene.settings.frame_fields) {
    if (name == fields::radius || !p.has_field(name)) {
      std::string known;
      for (const auto& f : p.field_names())
        if (f != fields::radius) known += (known.empty() ? "" : ", ") + f;
      diags.push_back({scene.source, fmt::format("[output] fields: '{}' is not a per-particle field of this scene{}; "
                                                 "fields here: {}",
                                                 name, name == fields::radius ? " to add (the radius is always written)" : "",
                                                 known.empty() ? "none" : known)});
    }
  }
  throw_if_diagnosed();
}

template <int D>
void Simulation<D>::State::setup_guard() {
  double sum_inv_mass = 0, shortest = std::numeric_limits<double>::infinity();
  for (double im : p.inv_mass) sum_inv_mass += im;
  for (int k = 0; k < D; ++k) shortest = std::min(shortest, box.length(k));
  divergence.setup(scene.settings, D, p.size(), sum_inv_mass, shortest, dt);
}

#define MODMD_INSTANTIATE(D)                                                                               \
  template Simulation<D>::State::State(const Scene&);                                                      \
  template void Simulation<D>::State::instantiate_components();                                            \
  template void Simulation<D>::State::scene_box(Box<D>&, bool&) const;                                     \
  template std::optional<std::size_t> Simulation<D>::State::plan_initializers(Box<D>&, bool&);             \
  template void Simulation<D>::State::run_initializers();                                                  \
  template void Simulation<D>::State::check_box_and_particles(std::size_t);                                \
  template void Simulation<D>::State::allocate_fields();                                                   \
  template void Simulation<D>::State::setup_components();                                                  \
  template void Simulation<D>::State::setup_forces(const Threads&);                                        \
  template void Simulation<D>::State::setup_finder(const Threads&, double);                                \
  template void Simulation<D>::State::check_energy_drift_has_sampler();                                    \
  template void Simulation<D>::State::check_frame_fields();                                                \
  template void Simulation<D>::State::setup_guard();
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

}  // namespace modmd
