// Checkpoints of a run (docs/reliability.md): the snapshot of the whole state, the scheduled
// and requested checkpoints, the failure checkpoint, and Simulation::restore, which puts a
// checkpoint's state in place of the initializers' so that the continued run is bit-identical.
#include <cstdio>
#include <set>

#include "simulation_state.hpp"

namespace modmd {
namespace {

template <class E>
void save_component(CheckpointData& c, const E& e) {
  auto& comp = c.components[base_label(*e.spec)];
  comp.plugin = e.spec->plugin->name;
  comp.rng = e.rng.state();
  e.obj->save_state(comp.state);
}

// "run.ckpt.h5" -> "run.failed.ckpt.h5"; any other name gets ".failed.h5" appended.
std::string failure_checkpoint_name(std::string file) {
  const std::string ext = ".ckpt.h5";
  if (file.size() > ext.size() && file.compare(file.size() - ext.size(), ext.size(), ext) == 0)
    return file.substr(0, file.size() - ext.size()) + ".failed.ckpt.h5";
  return file + ".failed.h5";
}

// Whatever does not fit refuses the restart (nothing is written before run()).
[[noreturn]] void refuse(const std::filesystem::path& file, const std::string& what) {
  throw Refusal(fmt::format("{}: {}", file.string(), what));
}

}  // namespace

// Every particle array in memory order, flattened.
template <int D>
void Simulation<D>::State::snapshot_particles(CheckpointData& c) const {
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
}

template <int D>
CheckpointData Simulation<D>::State::snapshot() const {
  CheckpointData c;
  c.dimension = D;
  c.step = step;
  c.time = time;
  c.scene = scene.resolved_toml;
  c.run_id = run_id;
  snapshot_particles(c);
  for (int k = 0; k < D; ++k) {
    c.box_lengths.push_back(box.length(k));
    c.box_periodic.push_back(box.periodic(k) ? 1 : 0);
  }
  c.evaluations = counters.evaluations;
  c.builds = counters.builds;
  c.final_step = final_step;
  c.potential_energy = potential.energy;
  c.virial = potential.virial;
  c.guard_energy = divergence.reference_energy;
  c.series = series;
  if (out) {
    c.output_file = out->path().string();
    c.output_lengths = out->rows();
  }
  parts.for_each_stepping([&](const auto& e) { save_component(c, e); });
  return c;
}

template <int D>
void Simulation<D>::State::write_checkpoint_now() {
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

// After a failure in step s: the particles as they were before it, with the components' state
// as the failure left it (not exact: marked so), in <output>.failed.ckpt.h5, for inspection and
// for a restart once the cause is fixed. Returns a note for the error message.
template <int D>
std::string Simulation<D>::State::write_failure_checkpoint(std::uint64_t s) {
  if (!checkpointing() || !last_good.holds(p) || s == 0) return "";
  const std::string file = failure_checkpoint_name(scene.settings.checkpoint_file);
  try {
    last_good.put_back(p);
    // No forces: keeping them would cost a third copy per step (24 bytes per particle); a
    // restart from a failure checkpoint computes them at its positions (restore()).
    std::fill(p.f.begin(), p.f.end(), Vec<D>{});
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

// The same components, in the same places, with the same plugins.
template <int D>
void Simulation<D>::State::check_checkpoint_components(const CheckpointData& c,
                                                       const std::filesystem::path& file) const {
  std::set<std::string> seen;
  for (const auto& spec : scene.components) {
    if (spec.kind == Kind::Initializer) continue;
    const std::string lab = base_label(spec);
    seen.insert(lab);
    auto it = c.components.find(lab);
    if (it == c.components.end())
      refuse(file, fmt::format("has no state for {}: the scene's components differ from the run that wrote the "
                               "checkpoint",
                               spec.label));
    if (it->second.plugin != spec.plugin->name)
      refuse(file, fmt::format("{} was plugin '{}' in the run that wrote the checkpoint, the scene says '{}'", lab,
                               it->second.plugin, spec.plugin->name));
  }
  for (const auto& [lab, comp] : c.components)
    if (!seen.count(lab)) refuse(file, fmt::format("holds {} ({}), which the scene does not have", lab, comp.plugin));
}

// The box and every particle array, the fields allocated as the scene's components need them.
template <int D>
void Simulation<D>::State::restore_particles(const CheckpointData& c, const std::filesystem::path& file) {
  Vec<D> L;
  std::array<bool, D> per;
  for (int k = 0; k < D; ++k) {
    L[k] = c.box_lengths[k];
    per[k] = c.box_periodic[k] != 0;
  }
  box.set(L, per);
  box_set = true;
  allocate_fields();
  p.clear();
  p.resize(c.n);
  for (std::size_t i = 0; i < c.n; ++i)
    for (int k = 0; k < D; ++k) {
      p.x[i][k] = c.x[i * D + k];
      p.v[i][k] = c.v[i * D + k];
      p.f[i][k] = c.f[i * D + k];
    }
  p.inv_mass = c.inv_mass;
  p.id = c.id;
  p.set_next_id(c.next_id);
  if (p.has_image()) {
    if (c.image.empty()) refuse(file, "was written without image counters, which this scene needs");
    for (std::size_t i = 0; i < c.n; ++i)
      for (int k = 0; k < D; ++k) p.image[i][k] = c.image[i * D + k];
  }
  for (const auto& name : p.field_names()) {
    auto it = c.fields.find(name);
    if (it == c.fields.end() || it->second.first != p.field_components(name) ||
        it->second.second.size() != p.field(name).size())
      refuse(file, fmt::format("has no per-particle field '{}' of the right size", name));
    p.field(name) = it->second.second;
  }
}

// Each component's random stream and saved state, after its setup.
template <int D>
void Simulation<D>::State::restore_components(CheckpointData& c, const std::filesystem::path& file) {
  parts.for_each_stepping([&](auto& e) {
    auto& comp = c.components.at(base_label(*e.spec));
    e.rng.set_state(comp.rng);
    try {
      e.obj->load_state(comp.state);
    } catch (const std::exception& ex) {
      refuse(file, fmt::format("restoring {}: {}", e.spec->label, ex.what()));
    }
  });
}

template <int D>
void Simulation<D>::State::restore_counters(const CheckpointData& c) {
  p.restore_generation(c.generation);
  step = c.step;
  time = c.time;
  counters.evaluations = c.evaluations;
  counters.builds = c.builds;
  final_step = c.final_step;
  potential.energy = c.potential_energy;
  potential.virial = c.virial;
  series = c.series;
  divergence.reference_energy = c.guard_energy;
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
  if (c.dimension != D) refuse(file, fmt::format("is a {}D checkpoint, the scene is {}D", c.dimension, D));
  if (!c.exact)
    std::fprintf(stderr,
                 "modmd: warning: %s was written after a failure: the particles are those before the failing step, "
                 "the components' internal state is the one the failure left; the continued run is not the one "
                 "the failed run would have made\n",
                 file.c_str());
  st.check_checkpoint_components(c, file);
  st.restore_particles(c, file);
  st.setup_components();
  st.restore_components(c, file);
  st.restore_counters(c);
  if (appends) st.run_id = c.run_id;
  st.restored = std::move(c);
}

#define MODMD_INSTANTIATE(D)                                                    \
  template void Simulation<D>::State::write_checkpoint_now();                   \
  template std::string Simulation<D>::State::write_failure_checkpoint(std::uint64_t); \
  template void Simulation<D>::restore(const std::filesystem::path&);
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

}  // namespace modmd
