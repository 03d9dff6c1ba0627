// Sampling: which steps sample (the analyzers' and the trajectory's schedules), what the final
// force evaluation of such a step computes, the analyzers' samples and the trajectory frames.
#include <algorithm>
#include <cmath>

#include "simulation_state.hpp"

namespace modmd {

template <int D>
bool Simulation<D>::State::trajectory_due(std::uint64_t s) const {
  return out && trajectory_schedule.due(s);
}

template <int D>
bool Simulation<D>::State::any_sample(std::uint64_t s) const {
  if (trajectory_due(s)) return true;
  return std::any_of(parts.analyzers.begin(), parts.analyzers.end(), [s](const auto& a) { return a.schedule.due(s); });
}

// Energy, virial and per-particle energy if an analyzer sampling step s needs them; then the
// thermostats' needs too (their conserved quantities are sampled beside the analyzers).
template <int D>
ForceRequest Simulation<D>::State::request_for(std::uint64_t s) const {
  ForceRequest r;
  bool sampled = false;
  for (const auto& a : parts.analyzers) {
    if (!a.schedule.due(s)) continue;
    const auto req = a.obj->requirements();
    r.energy |= req.energy;
    r.virial |= req.virial;
    r.per_particle_energy |= req.per_particle_energy;
    sampled = true;
  }
  if (sampled)
    for (const auto& t : parts.thermostats) {
      const auto tr = t.obj->requirements();
      r.energy |= tr.energy;
      r.virial |= tr.virial;
    }
  return r;
}

template <int D>
void Simulation<D>::State::Recorder::scalar(const std::string& name, double value, const std::string& unit) {
  auto& ser = st.series[name];
  ser.first.push_back(value);
  if (ser.second.empty()) ser.second = unit;
  if (st.on_scalar) st.on_scalar(name, st.step, st.time, value);
  if (st.out) st.out->scalar(name, st.step, st.time, value, unit);
}

template <int D>
void Simulation<D>::State::Recorder::vector(const std::string& name, std::span<const double> v,
                                            const std::string& unit) {
  if (st.out) st.out->vector(name, st.step, st.time, v, unit);
}

template <int D>
void Simulation<D>::State::sample_analyzers(std::uint64_t s, Recorder& rec, bool& wrote) {
  for (auto& a : parts.analyzers) {
    if (!a.schedule.due(s)) continue;
    if (a.obj->requirements().energy && !std::isfinite(potential.energy))
      throw RunError(fmt::format("step {}: non-finite potential energy{}", s, culprit_energy()));
    SampleContext<D> ctx{p, box, s, time, potential, parts.const_forces};
    try {
      a.obj->sample(ctx, rec);
    } catch (const std::exception& e) {
      throw RunError(fmt::format("step {}: {} failed: {}", s, a.spec->label, e.what()));
    }
    wrote = true;
  }
}

template <int D>
void Simulation<D>::State::sample(std::uint64_t s) {
  bool wrote = false;
  Recorder rec(*this);
  sample_analyzers(s, rec, wrote);
  if (wrote) {  // the thermostats' conserved quantities beside the analyzers' samples
    SampleContext<D> ctx{p, box, s, time, potential, parts.const_forces};
    for (auto& t : parts.thermostats) t.obj->sample_state(ctx, rec);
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

namespace {

// A frame's arrays, in id order; the pointers of H5mdWriter::Frame point into them.
template <int D>
struct FrameArrays {
  std::vector<double> x, v, radius;
  std::vector<std::int32_t> image;
  std::vector<std::int64_t> id;
  std::vector<std::vector<double>> fields;  // [output] fields, in their order, per component
  std::vector<std::string> field_names;     // name, or name_x, name_y, name_z per component
};

// Wrapped positions with image counters, and the ids.
template <int D>
void fill_positions(FrameArrays<D>& a, const Particles<D>& p, const Box<D>& box,
                    const std::vector<std::uint32_t>& order) {
  const std::size_t n = p.size();
  a.x.resize(n * D);
  a.image.resize(p.has_image() ? n * D : 0);
  a.id.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    const auto i = order[r];
    Vec<D> xi = p.x[i];
    IVec<D> im = p.has_image() ? p.image[i] : IVec<D>{};
    box.wrap(xi, im);
    for (int k = 0; k < D; ++k) a.x[r * D + k] = xi[k];
    if (p.has_image())
      for (int k = 0; k < D; ++k) a.image[r * D + k] = im[k];
    a.id[r] = p.id[i];
  }
}

template <int D>
void fill_velocities_and_fields(FrameArrays<D>& a, const Particles<D>& p, const SceneSettings& S,
                                const std::vector<std::uint32_t>& order) {
  const std::size_t n = p.size();
  if (S.write_velocities) {
    a.v.resize(n * D);
    for (std::size_t r = 0; r < n; ++r)
      for (int k = 0; k < D; ++k) a.v[r * D + k] = p.v[order[r]][k];
  }
  if (p.has_field(fields::radius)) {
    const auto& R = p.field(fields::radius);
    a.radius.resize(n);
    for (std::size_t r = 0; r < n; ++r) a.radius[r] = R[order[r]];
  }
  for (const auto& name : S.frame_fields) {
    const auto& F = p.field(name);
    const std::size_t c = static_cast<std::size_t>(p.field_components(name));
    for (std::size_t k = 0; k < c; ++k) {  // a field of several components: one series each
      a.field_names.push_back(c == 1 ? name : name + "_" + "xyz"[k]);
      auto& e = a.fields.emplace_back(n);
      for (std::size_t r = 0; r < n; ++r) e[r] = F[order[r] * c + k];
    }
  }
}

}  // namespace

// Writes wrapped positions with image counters, in id order. The state itself is not wrapped
// here: between neighbour-list builds positions must not jump by a box length (PairList).
template <int D>
void Simulation<D>::State::write_frame(std::uint64_t s, double t) {
  const auto& S = scene.settings;
  const auto order = p.id_order();
  FrameArrays<D> a;
  fill_positions(a, p, box, order);
  fill_velocities_and_fields(a, p, S, order);
  std::vector<double> edges(box.lengths().begin(), box.lengths().end());
  H5mdWriter::Frame f{s, t, p.size(), a.x.data()};
  for (std::size_t k = 0; k < a.fields.size(); ++k) f.fields.emplace_back(a.field_names[k], a.fields[k].data());
  f.velocity = a.v.empty() ? nullptr : a.v.data();
  f.image = a.image.empty() ? nullptr : a.image.data();
  f.id = a.id.data();
  f.radius = a.radius.empty() ? nullptr : a.radius.data();
  // The writer has a box/edges time series only for a time-dependent box (trajectory_every > 0);
  // otherwise /particles/all/box/edges is a static dataset and must not be appended to.
  f.box_edges = S.trajectory_every > 0 ? edges.data() : nullptr;
  out->write_frame(f);
}

template <int D>
void Simulation<D>::record(const std::string& name, double value, const std::string& unit) {
  typename State::Recorder rec(*s_);
  rec.scalar(name, value, unit);
}

#define MODMD_INSTANTIATE(D)                                                   \
  template void Simulation<D>::record(const std::string&, double, const std::string&); \
  template bool Simulation<D>::State::trajectory_due(std::uint64_t) const;     \
  template bool Simulation<D>::State::any_sample(std::uint64_t) const;         \
  template ForceRequest Simulation<D>::State::request_for(std::uint64_t) const; \
  template struct Simulation<D>::State::Recorder;                              \
  template void Simulation<D>::State::sample(std::uint64_t);                   \
  template void Simulation<D>::State::write_frame(std::uint64_t, double);
MODMD_INSTANTIATE(2)
MODMD_INSTANTIATE(3)
#undef MODMD_INSTANTIATE

}  // namespace modmd
