#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "modmd/box.hpp"
#include "modmd/observables.hpp"
#include "modmd/particles.hpp"
#include "modmd/rng.hpp"
#include "modmd/state.hpp"

namespace modmd {

enum class Kind { Initializer, NeighbourFinder, Force, Integrator, Thermostat, Analyzer };
const char* to_string(Kind k);     // "init", "neighbours", "force", ... (the scene's section name)
const char* describe_kind(Kind k);  // "initializer", "neighbour finder", ...

// What a component needs from the rest of the pipeline. The pipeline checks the combination of
// all components before step 0 and allocates only the fields somebody declared.
struct Requirements {
  std::vector<std::string> fields;    // per-particle fields read (must be provided by someone)
  std::vector<std::string> provides;  // fields this component fills (initializers)
  bool image = false;                 // needs image counters (unwrapped positions)
  bool energy = false;                // analyzer: total potential energy on its sample steps
  bool virial = false;                // analyzer: virial on its sample steps
  bool per_particle_energy = false;   // analyzer: the "energy" field on its sample steps
};

// Base of every plugin object. One instance per scene entry, for one dimension.
class Component {
 public:
  virtual ~Component();
  virtual Requirements requirements() const { return {}; }
  // Checkpoints (docs/reliability.md): everything the component changes during the run and the
  // continued run needs (history, accumulators, counters, cached per-index arrays) goes into
  // save_state(); on a restart load_state() gets it back, after setup(). The pipeline itself
  // saves the particles, the box, the step and time, and the component's random stream (the
  // Rng the SetupContext hands out keeps its identity, so a stored pointer stays valid).
  virtual void save_state(StateArchive&) const {}
  virtual void load_state(const StateArchive&) {}
  // Name of the component in the scene, set by the pipeline ("force[0] (lennard-jones)").
  const std::string& label() const { return label_; }
  void set_label(std::string l) { label_ = std::move(l); }

 private:
  std::string label_;
};

// Everything a component may touch during setup: the state after the initializers ran, its own
// random stream and the scene's time step (0 when there is no integrator).
template <int D>
struct SetupContext {
  Particles<D>& particles;
  const Box<D>& box;
  Rng& rng;
  double dt;
};

// ---- initializers ---------------------------------------------------------------------------
template <int D>
struct InitContext {
  Particles<D>& particles;
  Box<D>& box;
  bool& box_set;  // an initializer that sets the box sets this to true
  Rng& rng;
};
// What plan() may see and change: the box, and how many particles the initializers before this
// one would have created.
template <int D>
struct PlanContext {
  Box<D>& box;
  bool& box_set;
  std::size_t particles;
};
template <int D>
class Initializer : public Component {
 public:
  virtual void apply(InitContext<D>& ctx) = 0;  // once, before step 0, in scene order
  // apply() without creating particles, for `modmd validate` (which checks a scene of a billion
  // particles without allocating them): set the box as apply() would, check what apply()
  // checks, and return the number of particles apply() would add. std::nullopt (the default):
  // the initializer cannot tell without doing the work, and validation runs apply() instead.
  virtual std::optional<std::size_t> plan(PlanContext<D>&) const { return std::nullopt; }
};

// ---- neighbour finders ----------------------------------------------------------------------
// A half neighbour list in compressed-row form: the partners of particle i are
// j[offset[i]] ... j[offset[i+1]-1]; each unordered pair appears once. The list holds every pair
// closer than `radius` = largest pair cutoff + skin at build time.
// Each row is split at image[i]: for partners j[offset[i]] ... j[image[i]-1] the plain
// difference x_i - x_j is already the nearest image; only j[image[i]] ... j[offset[i+1]-1] need
// Box::minimum_image. This stays true until the next build because positions are wrapped only
// right before a build and the periodic box is at least 2 * radius long: a pair whose image
// would change is then farther apart than the cutoff either way.
//
// Compact form (compact == true; only when every pair force of the scene reads it, see
// Force::reads_compact_pairs): j is empty, offset and image count 16-bit words of `code`, and
// each part of a row (plain, then across a face) holds its partners, in the same order as the
// plain form would, as offsets from a base: a word w != 0x8000, read as a signed 16-bit number,
// means j = base + w; the word 0x8000 (escape) is followed by two words with j itself (low half
// first), and base becomes j + bias. base starts at i + bias in each part, so a word reaches
// i - 16383 ... i + 49151: a half stencil of particles in cell order mostly lies ahead of i
// (cell-list: up to two cell layers of its pencil). Partners close in memory to i (particles in
// lattice or cell order) mostly fit in one word: 2 bytes per pair instead of 4. The words of a
// chunk decode independently of each other (no running sum), so a kernel decodes 8 at once.
// Hot loops decode inline; other readers call partners().
struct PairList {
  std::vector<std::uint32_t> offset;  // size N+1
  std::vector<std::uint32_t> image;   // size N: start of the partners that need minimum_image
  std::vector<std::uint32_t> j;
  bool compact = false;
  std::vector<std::uint16_t> code;  // compact form: the rows' words, then 8 spare zero words
  std::size_t count = 0;            // compact form: number of pairs
  double radius = 0;
  std::uint64_t builds = 0;      // incremented at each rebuild
  std::uint64_t candidates = 0;  // candidate pairs the last build examined (0 if not counted)
  std::size_t cells = 0;         // cells of the last build (0 if the finder has none)
  double stencil = 0;            // mean number of cells in a half stencil, the own cell included
  std::size_t pairs() const { return compact ? count : j.size(); }
  // Calls f(j, across_face) for the partners of row i, in list order (either form).
  template <class F>
  void partners(std::size_t i, F&& f) const {
    if (!compact) {
      for (std::uint32_t q = offset[i]; q < offset[i + 1]; ++q) f(j[q], q >= image[i]);
      return;
    }
    for (int part = 0; part < 2; ++part) {
      const std::uint32_t q0 = part ? image[i] : offset[i], q1 = part ? offset[i + 1] : image[i];
      std::uint32_t base = start(i);
      for (std::uint32_t q = q0; q < q1;) f(decode(code.data(), q, base), part == 1);
    }
  }
  static constexpr std::uint16_t escape = 0x8000;
  static constexpr std::uint32_t bias = 16384;  // base - i at the start of a part
  // The base at the start of each part of row i.
  static std::uint32_t start(std::size_t i) { return static_cast<std::uint32_t>(i) + bias; }
  // The words of one part of a row: partners p[0..n), from `base` on (start(i) for a part's
  // first; it is left where the part ends). w needs room for 3 n. Returns the words written.
  static std::size_t encode(const std::uint32_t* p, std::size_t n, std::uint32_t& base, std::uint16_t* w) {
    std::size_t k = 0;
    for (std::size_t q = 0; q < n; ++q) {
      const std::uint32_t jq = p[q];
      const std::int64_t d = static_cast<std::int64_t>(jq) - static_cast<std::int64_t>(base);
      if (d >= -32767 && d <= 32767) {
        w[k++] = static_cast<std::uint16_t>(static_cast<std::int16_t>(d));
      } else {
        w[k++] = escape;
        w[k++] = static_cast<std::uint16_t>(jq & 0xFFFFu);
        w[k++] = static_cast<std::uint16_t>(jq >> 16);
        base = jq + bias;
      }
    }
    return k;
  }
  // One partner from word q on (q advances by 1 or 3; an escape moves base).
  static std::uint32_t decode(const std::uint16_t* c, std::uint32_t& q, std::uint32_t& base) {
    const std::uint16_t w = c[q];
    if (w != escape) {
      ++q;
      return base + static_cast<std::uint32_t>(static_cast<std::int32_t>(static_cast<std::int16_t>(w)));
    }
    const std::uint32_t j = escaped(c, q);
    q += 3;
    base = j + bias;
    return j;
  }
  // The partner of the escape at word q.
  static std::uint32_t escaped(const std::uint16_t* c, std::uint32_t q) {
    return static_cast<std::uint32_t>(c[q + 1]) | (static_cast<std::uint32_t>(c[q + 2]) << 16);
  }
};

template <int D>
class NeighbourFinder : public Component {
 public:
  // cutoff: the largest pair-force cutoff of the scene. Returns the list radius it will use.
  virtual double setup(const SetupContext<D>& ctx, double cutoff) = 0;
  // Called before every force evaluation. true: the list must be rebuilt (positions moved too
  // far). The pipeline then wraps the positions into the box and calls build().
  virtual bool needs_rebuild(const Particles<D>& p, const Box<D>& box) = 0;
  virtual void build(const Particles<D>& p, const Box<D>& box) = 0;
  virtual const PairList& pairs() const = 0;
  // The smallest periodic box length the finder can handle for its radius (2 * radius: the
  // minimum image must be unique).
  virtual double min_box_length() const { return 2.0 * pairs().radius; }
  // Spatial re-sorting: when sort_due() is true at the start of a step, the pipeline asks for a
  // permutation (new index i holds old index order[i]) and applies it to every particle array
  // (Particles::reorder; ids stay). Components that keep per-index arrays across steps must
  // watch Particles::generation().
  virtual bool sort_due() const { return false; }
  // Called once after setup(): true when every pair force reads the compact list form, so the
  // finder may build it (PairList::compact).
  virtual void allow_compact(bool) {}
  virtual void sort_order(const Particles<D>&, std::vector<std::uint32_t>& order) { order.clear(); }
};

// ---- forces ---------------------------------------------------------------------------------
// What the pipeline asks of one force evaluation. Energy and virial are requested only on steps
// that an analyzer or the output samples; forces are always computed.
struct ForceRequest {
  bool energy = false;
  bool virial = false;
  bool per_particle_energy = false;  // add into the "energy" field (allocated by the pipeline)
  bool final_stage = true;           // false: a trial stage of a multi-stage integrator
};
struct ForceResult {
  double energy = 0;  // total potential energy
  double virial = 0;  // sum over pairs of r_ij . F_ij (plus external contributions if defined)
};

template <int D>
struct ForceContext {
  Particles<D>& particles;  // forces are added into particles.f
  const Box<D>& box;
  const PairList* pairs;  // null unless the force declared a cutoff
  double time;
  std::uint64_t step;
};

template <int D>
class Force : public Component {
 public:
  // > 0: a pair force over the neighbour list with this cutoff. 0: external/single-particle.
  // Asked after setup() (a cutoff may depend on the particles, e.g. their largest radius).
  virtual double cutoff() const { return 0; }
  // true: the force's pair loops read the compact form of the list as well (PairList). The
  // finder builds the compact form only when every pair force of the scene says so.
  virtual bool reads_compact_pairs() const { return false; }
  virtual void setup(const SetupContext<D>&) {}
  // Adds forces (and on request energy and virial) at the current positions. Must not change
  // any internal history: it may be called at trial states.
  virtual void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) = 0;
  // Forces with history (e.g. capillary bridges) update it here. The pipeline calls it exactly
  // once per accepted step, at the accepted positions, right before the final-stage compute().
  virtual bool has_history() const { return false; }
  virtual void accept(const ForceContext<D>&) {}
  // What the pipeline calls for a force with history at the accepted state: accept() then
  // compute(). A force may override it to do both in one pass over its pairs.
  virtual void accept_and_compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    accept(ctx);
    compute(ctx, req, out);
  }
  // Forces that keep pair bonds (capillary bridges, contacts) list them for analyzers: the
  // particle indices of each bond and its rupture distance. Called on sample steps only.
  struct Bond {
    std::uint32_t i, j;
    double rupture;
  };
  virtual void bonds(const Particles<D>&, std::vector<Bond>& out) const { out.clear(); }
};

// ---- integrators ----------------------------------------------------------------------------
enum class Stage { Trial, Final };

// Supplied by the pipeline: evaluates all forces at the current positions into particles.f
// (zeroing it first). Stage::Final marks the evaluation at the accepted end-of-step state; it
// commits force history and, on sampled steps, computes energy and virial.
template <int D>
class ForceEvaluator {
 public:
  virtual ~ForceEvaluator() = default;
  virtual void evaluate(Stage stage) = 0;
  virtual std::uint64_t evaluations() const = 0;
};

template <int D>
struct StepContext {
  Particles<D>& particles;
  const Box<D>& box;
  ForceEvaluator<D>& forces;
  double time;  // at the start of the step
  std::uint64_t step;  // the step being made (1 for the first)
};

template <int D>
class Integrator : public Component {
 public:
  virtual double dt() const = 0;
  virtual void setup(const SetupContext<D>&) {}
  // Advances by dt. On entry particles.f holds the forces at the current positions; on exit it
  // must hold the forces at the new positions, from a Stage::Final evaluation.
  virtual void step(StepContext<D>& ctx) = 0;
};

// ---- thermostats ----------------------------------------------------------------------------
template <int D>
struct SampleContext;
template <int D>
struct ThermostatContext {
  Particles<D>& particles;
  const Box<D>& box;
  double time;
  double dt;
  std::uint64_t step;
};
template <int D>
class Thermostat : public Component {
 public:
  virtual void setup(const SetupContext<D>&) {}
  virtual void apply(ThermostatContext<D>& ctx) = 0;  // once per step, after the integrator
  virtual void sample(ObservableSink&) {}              // conserved quantities etc.
  // sample() with the sampled state: ctx.potential holds the energy if requirements().energy
  // (e.g. for an extended conserved energy K + U + reservoir). The default calls sample(out).
  virtual void sample_state(const SampleContext<D>&, ObservableSink& out) { sample(out); }
};

// ---- analyzers ------------------------------------------------------------------------------
template <int D>
struct SampleContext {
  const Particles<D>& particles;
  const Box<D>& box;
  std::uint64_t step;
  double time;
  const ForceResult& potential;   // valid as far as requirements() asked for it
  const std::vector<const Force<D>*>& forces;  // the scene's forces (for Force::bonds)
};
template <int D>
class Analyzer : public Component {
 public:
  virtual void setup(const SetupContext<D>&) {}
  virtual void sample(const SampleContext<D>& ctx, ObservableSink& out) = 0;
  virtual void finish(ObservableSink&) {}  // after the last step
};

}  // namespace modmd
