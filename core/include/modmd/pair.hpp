#pragma once
// The pair layer: a pair force is an *evaluator* (the physics of one pair and its parameters),
// and the layer owns everything else: the walk over the neighbour list in whatever form the
// finder built it (by rows, or by list entries where rows are short: kernel.hpp), the minimum image, the cutoff mask, SIMD lanes and their remainder, threads
// (row splits, per-thread buffers, sums in thread order: bit-reproducible for a fixed thread
// count), energy, virial and per-particle energies only on the evaluations that ask for them,
// per-species coefficients, per-particle extra outputs (e.g. torques) and the pair history of
// bonded forces (kept by particle-id pair across rebuilds, re-sorts and checkpoints).
//
// An evaluator E is a class with
//   explicit E(const modmd::Params&);        // its keys (the schema is in the plugin manifest)
//   double cutoff() const;                   // the largest distance at which a pair interacts
//   template <class P> void operator()(P& p) const;
//     // p.r2, p.d (and what E::inputs asks for) in; p.force = |F|/r (> 0 repulsive) and
//     // p.energy = U out. P::number is double or pair::real (a SIMD vector of pairs): write the
//     // body once with +, -, *, / and pair::sqrt, exp, select, ... Lanes past the cutoff are
//     // masked by the layer; energy is computed only where it is asked for (the optimiser drops
//     // it elsewhere).
// and optionally
//   static constexpr unsigned inputs = pair::radius | pair::velocity | pair::mass
//                                      | pair::angular_velocity;
//   double radius() const;                   // > 0: one radius for all particles (no field read)
//   template <int D> void setup(const SetupContext<D>&);  // before cutoff() is asked
//   template <class P> auto interacts(const P& p) const;  // the mask of interacting pairs
//                                            // (default p.r2 < cutoff()^2)
//   static constexpr int coefficients = K;   // K numbers per species pair in p.c, from the
//   int species() const;                     //   "species" field (0 ... species()-1) and
//   std::array<double, K> coefficients_for(int a, int b) const;
//   static constexpr int extras = X;         // p.extra_i / p.extra_j: X outputs per particle,
//   static constexpr const char* extra_field = "torque";  // into this field (else the layer's
//                                            //   own buffer, handed to accepted())
//   static constexpr int extra_field_components = F;  // only the first F extras go into the
//                                            //   field, the rest into the layer's buffer
//   bool extras_wanted(bool accepted) const; // whether this evaluation computes them
//   static constexpr std::array<const char*, N> provides = {...};  // more fields it fills
//   template <int D> void begin_pass(const ForceContext<D>&);  // before each pass
//   template <int D> void corrections(const Particles<D>&, const Box<D>&, ForceResult&,
//                                     double* per_particle_energy) const;  // e.g. tail terms
//   static constexpr const char* energy_field = "bridge_energy";  // per-particle pair energy
//                                            //   on energy steps, besides "energy"
//   static constexpr bool noncentral = true; // p.fv: a force on i (-p.fv on j) besides p.force d
// Bonded evaluators (history; static constexpr bool bonded = true) also have
//   template <class P> auto bond(P& p) const;  // at an accepted state: the new bond mask from
//                                            // p.bonded (the old one); may update p.history
//   static constexpr int history = H;        // values per bond in p.history (0: a flag only)
//   double event(const pair::Event<D>&) const;  // energy a formation / breaking dissipates
//   double rupture(double Ri, double Rj) const;  // distance at which a bond breaks (analyzers)
//   template <int D> void accepted(const pair::Accepted<D>&) const;  // after an accepted pass
// and get the per-particle fields "bridges" (bonds per particle) and "dissipated_energy".
//
// MODMD_PAIR_PLUGIN(E, "name", "version", "description", {params...}) is the whole plugin.
// docs/writing-plugins.md has a complete example.
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "modmd/pair/bonds.hpp"
#include "modmd/pair/buffers.hpp"
#include "modmd/pair/evaluator.hpp"
#include "modmd/pair/kernel.hpp"
#include "modmd/pair/simd.hpp"
#include "modmd/pair_list.hpp"
#include "modmd/parallel.hpp"
#include "modmd/plugin.hpp"

namespace modmd::pair {

inline constexpr const char* species_field = "species";

// What a bonded evaluator's accepted() hook gets after an accepted pass.
template <int D>
struct Accepted {
  Particles<D>& particles;
  const double* extras;  // the extra outputs of this pass not in E::extra_field,
                         // extras_of<E>() - field_extras_of<E>() per particle (or null)
  double dt;
};

namespace detail {
template <bool... Done, class F>
void with_bools(F&& f) {
  f.template operator()<Done...>();
}
template <bool... Done, class F, class... Rest>
void with_bools(F&& f, bool b, Rest... rest) {
  if (b) with_bools<Done..., true>(f, rest...);
  else with_bools<Done..., false>(f, rest...);
}
}  // namespace detail

// How the loop walks a plain list (kernel.hpp): by rows, by entries, or chosen by the mean row
// length (automatic, the default). The compact form always goes by rows.
enum class Traversal { automatic, rows, entries };

// The environment's choice: MODMD_PAIR_TRAVERSAL = automatic (or unset), rows or entries
// (for comparisons; docs/performance.md).
inline Traversal traversal_from_environment() {
  const char* v = std::getenv("MODMD_PAIR_TRAVERSAL");
  const std::string_view s = v ? v : "";
  if (s.empty() || s == "automatic") return Traversal::automatic;
  if (s == "rows") return Traversal::rows;
  if (s == "entries") return Traversal::entries;
  throw std::runtime_error("MODMD_PAIR_TRAVERSAL='" + std::string(s) + "': expected automatic, rows or entries");
}

template <int D, class E>
class PairForce final : public Force<D> {
  static constexpr unsigned in = inputs_of<E>();
  static constexpr int K = coefficients_of<E>(), X = extras_of<E>(), H = history_of<E>();
  static constexpr int XF = field_extras_of<E>();  // the extras that go into E::extra_field
  static constexpr bool bonded = bonded_of<E>();
  // an evaluator is written once for double and for pair::real: both must compile
  [[maybe_unused]] static constexpr auto scalar_ = &evaluate_scalar<D, E>;

 public:
  explicit PairForce(const Params& p) : e_(p), traversal_(traversal_from_environment()) {}
  const E& evaluator() const { return e_; }
  // For tests and benchmarks: the traversal to use, and whether the last evaluation went by entries.
  void set_traversal(Traversal t) { traversal_ = t; }
  bool by_entries() const { return by_entries_; }

  Requirements requirements() const override {
    Requirements r;
    if constexpr ((in & radius) != 0)
      if (fixed_radius() <= 0) r.fields.push_back(fields::radius);
    if constexpr (K > 0) r.fields.push_back(species_field);
    if constexpr (bonded) r.provides = {"bridges", "dissipated_energy"};
    if constexpr (requires { E::energy_field; }) r.provides.push_back(E::energy_field);
    if constexpr (requires { E::provides; })
      for (const char* f : E::provides) r.provides.push_back(f);
    return r;
  }
  void setup(const SetupContext<D>& ctx) override {
    threads_ = ctx.threads;
    split_.set_measured(ctx.threads.measured);
    dt_ = ctx.dt;
    if constexpr (requires { e_.setup(ctx); }) e_.setup(ctx);
    if constexpr ((in & radius) != 0)
      if (fixed_radius() <= 0)
        for (double R : ctx.particles.field(fields::radius))
          if (!(R > 0) || !std::isfinite(R)) throw std::runtime_error("every radius must be > 0 and finite");
    rc_ = e_.cutoff();
    if constexpr (K > 0) make_table();
    if constexpr (requires { E::extra_field; }) ctx.particles.enable_field(E::extra_field, XF);
  }
  double cutoff() const override { return rc_; }
  bool has_history() const override { return bonded; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    evaluate<false>(ctx, req, out);
  }
  // Bonds form and break at the accepted state in the same pass that computes its forces.
  void accept_and_compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    evaluate<bonded>(ctx, req, out);
  }
  void accept(const ForceContext<D>& ctx) override {  // alone (the pipeline calls the fused pass)
    auto keep = ctx.particles.f;
    ForceResult r;
    evaluate<bonded>(ctx, ForceRequest{}, r);
    ctx.particles.f = std::move(keep);
  }
  void bonds(const Particles<D>& P, std::vector<typename Force<D>::Bond>& out) const override {
    out.clear();
    if constexpr (bonded) {
      if (!list_) return;
      bonds_.each(*list_, [&](std::uint32_t i, std::uint32_t j, std::uint32_t) {
        out.push_back({i, j, rupture(radius_of(P, i), radius_of(P, j))});
      });
    }
  }
  void save_state(StateArchive& a) const override {
    if constexpr (bonded) bonds_.save(a);
  }
  void load_state(const StateArchive& a) override {
    if constexpr (bonded) bonds_.load(a);
  }

 private:
  double fixed_radius() const {
    if constexpr (requires { e_.radius(); }) return e_.radius();
    else return 0.0;
  }
  double radius_of(const Particles<D>& P, std::size_t i) const {
    if constexpr ((in & radius) != 0) {
      const double R = fixed_radius();
      return R > 0 ? R : P.field(fields::radius)[i];
    } else {
      return 0.0;
    }
  }
  double rupture(double Ri, double Rj) const {
    if constexpr (requires { e_.rupture(Ri, Rj); }) return e_.rupture(Ri, Rj);
    else return rc_;
  }
  void make_table() {
    const int S = e_.species();
    if (S < 1) throw std::runtime_error("an evaluator with coefficients needs at least one species");
    species_count_ = static_cast<std::uint32_t>(S);
    table_.assign(static_cast<std::size_t>(S) * static_cast<std::size_t>(S) * K, 0.0);
    for (int a = 0; a < S; ++a)
      for (int b = 0; b < S; ++b) {
        const std::array<double, K> c = e_.coefficients_for(a, b);
        std::copy(c.begin(), c.end(), table_.begin() + (static_cast<std::ptrdiff_t>(a) * S + b) * K);
      }
  }
  // The species field as indices, checked (again when the particles' indices changed).
  void read_species(const Particles<D>& P) {
    if (species_generation_ == P.generation() && species_.size() == P.size()) return;
    const auto& s = P.field(species_field);
    species_.resize(P.size());
    for (std::size_t i = 0; i < P.size(); ++i) {
      const double v = s[i];
      if (!(v >= 0) || v >= species_count_ || v != static_cast<double>(static_cast<std::uint32_t>(v)))
        throw std::runtime_error("particle " + std::to_string(P.id[i]) + " has species " + std::to_string(v) +
                                 "; the species are 0 ... " + std::to_string(species_count_ - 1));
      species_[i] = static_cast<std::uint32_t>(v);
    }
    species_generation_ = P.generation();
  }
  // One radius for all particles: the evaluator's own, or a field whose values are all equal.
  double uniform_radius(const Particles<D>& P) const {
    const double R = fixed_radius();
    if (R > 0 || P.size() == 0) return R;
    const double* r = P.field(fields::radius).data();
    const std::size_t n = P.size();
    const real r0(r[0]);
    mask differ(false);
    std::size_t i = 0;
    for (; i + width <= n; i += width) differ = differ | (real::load_unaligned(r + i) != r0);
    bool same = !any(differ);
    for (; i < n; ++i) same &= r[i] == r[0];
    return same ? r[0] : 0.0;
  }

  template <bool Fused>
  void evaluate(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    const PairList& L = *ctx.pairs;
    Particles<D>& P = ctx.particles;
    list_ = &L;
    if constexpr (bonded) {
      if (bonds_.sync(L, P)) recount(L, P);
      if constexpr (Fused) rupture_lost(ctx);
    }
    if constexpr (K > 0) read_species(P);
    if constexpr (requires { e_.begin_pass(ctx); }) e_.begin_pass(ctx);
    const bool per_particle = req.per_particle_energy || (has_energy_field() && req.energy);
    const bool energy = req.energy || req.virial || per_particle;
    bool extras = X > 0;
    if constexpr (requires { e_.extras_wanted(Fused); }) extras = extras && e_.extras_wanted(Fused);
    double R = 0;
    if constexpr ((in & radius) != 0) R = uniform_radius(P);
    detail::with_bools(
        [&]<bool En, bool PP, bool Xo, bool Un, bool Co>() {
          run<Mode<En, PP, Fused, Xo && (X > 0), Un && (in & radius) != 0, Co>>(ctx, req, out, R);
        },
        energy, per_particle, extras, R > 0, L.compact);
  }
  static constexpr bool has_energy_field() {
    if constexpr (requires { E::energy_field; }) return true;
    else return false;
  }

  // One evaluation in mode M: the loop's inputs, the threads' rows, the sums and the hooks after.
  template <class M>
  void run(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out, double uniform) {
    Particles<D>& P = ctx.particles;
    const int T = P.size() >= 2048 ? std::max(1, threads_.count) : 1;
    const Loop<D, E> k = loop_inputs<M>(ctx, uniform, T);
    split_.split(k.offset, P.size(), T, bounds_);
    run_threads<M>(k, T, destinations<M>(P, req), P);
    split_.update(k.offset, bounds_);
    if constexpr (M::energy) add_energy(ctx, req, out, T);
    if constexpr (bonded && M::fused) book_changes(ctx);
    if constexpr (requires { e_.accepted(std::declval<const Accepted<D>&>()); })
      if constexpr (M::fused) e_.accepted(Accepted<D>{P, M::extras && X > XF ? extras_.data() : nullptr, dt_});
  }
  // What the loop reads: the particles, the list (and how to walk it), the bonds, the box.
  template <class M>
  Loop<D, E> loop_inputs(const ForceContext<D>& ctx, double uniform, int T) {
    const PairList& L = *ctx.pairs;
    Particles<D>& P = ctx.particles;
    Loop<D, E> k;
    k.e = &e_;
    k.x = &P.x.data()->front();
    if constexpr ((in & velocity) != 0) k.v = &P.v.data()->front();
    if constexpr ((in & radius) != 0) {
      k.uniform_radius = uniform;
      if (!M::uniform) k.radius = P.field(fields::radius).data();
    }
    if constexpr ((in & mass) != 0) k.inv_mass = P.inv_mass.data();
    if constexpr ((in & angular_velocity) != 0) k.w = P.field(fields::angular_velocity).data();
    if constexpr (K > 0) {
      k.species = species_.data();
      k.table = table_.data();
      k.species_count = species_count_;
    }
    k.offset = L.offset.data();
    k.image = L.image.data();
    k.j = L.j.data();
    k.code = L.code.data();
    k.row_of = entry_rows(L, P);
    by_entries_ = k.row_of != nullptr;
    if constexpr (bonded) {
      k.on = bonds_.flags();
      for (int h = 0; h < H; ++h) k.history[h] = bonds_.values(h);
      k.row_start = bonds_.row_start_data(L);
    }
    k.rc2 = rc_ * rc_;
    k.safe2 = rc_ > 0 ? rc_ * rc_ : 1.0;
    for (int a = 0; a < D; ++a) {
      k.Lp[a] = ctx.box.periodic(a) ? ctx.box.length(a) : 0.0;
      k.invL[a] = ctx.box.periodic(a) ? 1.0 / ctx.box.length(a) : 0.0;
    }
    // per-particle channels: the pair energy, then the extras
    std::size_t S = 0;
    if constexpr (M::per_particle) k.c_energy = S++;
    if constexpr (M::extras) {
      k.c_extra = S;
      S += X;
    }
    k.stride = S;
    if constexpr (M::compact) size_row_buffers(L, T);
    return k;
  }
  // Thread t's rows [bounds_[t], bounds_[t + 1]) into its own buffers, then every thread reduces
  // a fixed range of particles over all buffers (in thread order: bit-reproducible for fixed T).
  template <class M>
  void run_threads(const Loop<D, E>& k, int T, const std::vector<typename ThreadChannels::Dest>& dest,
                   Particles<D>& P) {
    const std::size_t n = P.size(), S = k.stride;
    forces_.prepare(n, T);
    if (S > 0) channels_.prepare(n, S, T);
    changes_.resize(static_cast<std::size_t>(T));
    sums_.assign(2 * static_cast<std::size_t>(T), 0.0);
    Vec<D>* f = P.f.data();
#pragma omp parallel num_threads(T) if (T > 1)
    {
      const int t = T > 1 ? thread_index() : 0;
      const auto ut = static_cast<std::size_t>(t);
      Loop<D, E> kt = k;
      kt.f = &forces_.target(t, f)->front();
      if (S > 0) kt.channels = channels_.target(t);
      if constexpr (M::compact) kt.rowbuf = rowbuf_[ut].data(), kt.rowcap = rowcap_;
      kt.changes = &changes_[ut];
      kt.changes->clear();
      split_.begin(t);
      rows<D, E, M>(kt, bounds_[ut], bounds_[ut + 1]);
      split_.end(t);
      sums_[2 * ut] = kt.energy;
      sums_[2 * ut + 1] = kt.virial;
      if (T > 1) {
#pragma omp barrier
        std::size_t a, b;
        thread_range(n, t, T, a, b);
        forces_.reduce_and_clear(f, a, b);
        if (S > 0) channels_.reduce(dest, a, b);
      }
    }
    if (T > 1) forces_.cleared();
    else if (S > 0) channels_.reduce(dest, 0, n);
  }
  // The threads' energy and virial in thread order (reproducible for a fixed count), with the
  // evaluator's corrections.
  void add_energy(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out, int T) {
    double energy = 0, virial = 0;
    for (int t = 0; t < T; ++t) {
      energy += sums_[2 * static_cast<std::size_t>(t)];
      virial += sums_[2 * static_cast<std::size_t>(t) + 1];
    }
    ForceResult r{energy, virial};
    if constexpr (requires { e_.corrections(ctx.particles, ctx.box, r, nullptr); })
      e_.corrections(ctx.particles, ctx.box, r, req.per_particle_energy ? ctx.particles.field(fields::energy).data() : nullptr);
    out.energy += r.energy;
    out.virial += r.virial;
  }

  // Where each per-particle channel goes (the energy field(s), the extras' field or buffer),
  // zeroing what this force fills anew.
  template <class M>
  std::vector<typename ThreadChannels::Dest> destinations(Particles<D>& P, const ForceRequest& req) {
    std::vector<typename ThreadChannels::Dest> dest;
    const std::size_t n = P.size();
    if constexpr (M::per_particle) {  // into "energy" and/or the evaluator's energy field
      double* pe = req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
      double* be = nullptr;
      if constexpr (requires { E::energy_field; })
        if (req.energy) {
          be = P.field(E::energy_field).data();
          std::fill(be, be + n, 0.0);
        }
      dest.push_back({pe ? pe : be, 1, pe ? be : nullptr});
    }
    if constexpr (M::extras && XF > 0) {
      double* base = P.field(E::extra_field).data();
      for (int c = 0; c < XF; ++c) dest.push_back({base + c, static_cast<std::size_t>(XF)});
    }
    if constexpr (M::extras && X > XF) {
      extras_.assign(n * (X - XF), 0.0);
      for (int c = 0; c < X - XF; ++c) dest.push_back({extras_.data() + c, static_cast<std::size_t>(X - XF)});
    }
    return dest;
  }

  // The traversal by entries (kernel.hpp) for a plain list of short rows: each entry's row,
  // made once per list; null for the traversal by rows.
  const std::uint32_t* entry_rows(const PairList& L, const Particles<D>& P) {
    if (L.compact || traversal_ == Traversal::rows) return nullptr;
    if (traversal_ == Traversal::automatic && L.pairs() >= short_rows * width * L.rows()) return nullptr;
    if (row_of_builds_ != L.builds || row_of_generation_ != P.generation() || row_of_.size() != L.pairs()) {
      row_of_.resize(L.pairs());
      for (std::size_t i = 0; i < L.rows(); ++i)
        std::fill(row_of_.begin() + L.offset[i], row_of_.begin() + L.offset[i + 1], static_cast<std::uint32_t>(i));
      row_of_builds_ = L.builds;
      row_of_generation_ = P.generation();
    }
    return row_of_.data();
  }
  // Rows shorter than this many chunks on average go by entries.
  static constexpr std::size_t short_rows = 2;

  void size_row_buffers(const PairList& L, int T) {
    if (L.builds != scanned_ || rowbuf_.size() != static_cast<std::size_t>(T)) {
      std::uint32_t longest = 0;
      for (std::size_t i = 0; i < L.rows(); ++i) longest = std::max(longest, L.offset[i + 1] - L.offset[i]);
      rowcap_ = longest + 2 * width + 8;
      rowbuf_.resize(static_cast<std::size_t>(T));
      for (auto& b : rowbuf_) b.assign(2 * rowcap_, 0u);
      scanned_ = L.builds;
    }
  }

  // ---- bonds -------------------------------------------------------------------------------
  // The bonds per particle, after the bonds were carried over to a new list.
  void recount(const PairList& L, Particles<D>& P) {
    double* count = P.field("bridges").data();
    std::fill(count, count + P.size(), 0.0);
    bonds_.each(L, [&](std::uint32_t i, std::uint32_t j, std::uint32_t) {
      count[i] += 1.0;
      count[j] += 1.0;
    });
  }
  Event<D> event_of(const ForceContext<D>& ctx, std::uint32_t i, std::uint32_t j, bool formed) const {
    const Particles<D>& P = ctx.particles;
    Event<D> ev{i, j, formed, {}, 0.0, radius_of(P, i), radius_of(P, j), {}, dt_};
    for (int a = 0; a < D; ++a) {
      ev.d[a] = P.x[i][a] - P.x[j][a];
      ev.dv[a] = P.v[i][a] - P.v[j][a];
    }
    ctx.box.minimum_image(ev.d);
    ev.r = std::sqrt(dot<D>(ev.d, ev.d));
    return ev;
  }
  double dissipated(const Event<D>& ev) const {
    if constexpr (requires { e_.event(ev); }) return e_.event(ev);
    else return 0.0;
  }
  // Bonds that fell out of a rebuilt list (farther apart than the list radius): broken now.
  void rupture_lost(const ForceContext<D>& ctx) {
    auto& lost = bonds_.lost();
    if (lost.empty()) return;
    double* diss = ctx.particles.field("dissipated_energy").data();
    for (const auto& l : lost) {
      const double w = dissipated(event_of(ctx, l.i, l.j, false));
      diss[l.i] += 0.5 * w;
      diss[l.j] += 0.5 * w;
    }
    lost.clear();
  }
  // The bonds the pass formed and broke, in thread order (= list order).
  void book_changes(const ForceContext<D>& ctx) {
    Particles<D>& P = ctx.particles;
    double* diss = P.field("dissipated_energy").data();
    double* count = P.field("bridges").data();
    for (const auto& changes : changes_)
      for (const Change& c : changes) {
        const double w = dissipated(event_of(ctx, c.i, c.j, c.formed));
        diss[c.i] += 0.5 * w;
        diss[c.j] += 0.5 * w;
        const double dc = c.formed ? 1.0 : -1.0;
        count[c.i] += dc;
        count[c.j] += dc;
      }
  }

  E e_;
  double rc_ = 0, dt_ = 0;
  Threads threads_;
  RowSplit split_;
  std::vector<std::size_t> bounds_;
  ThreadForces<D> forces_;
  ThreadChannels channels_;
  std::vector<std::vector<Change>> changes_;
  std::vector<double> sums_, extras_;
  std::vector<std::vector<std::uint32_t>> rowbuf_;  // per thread (compact form)
  std::uint64_t scanned_ = ~std::uint64_t{0};        // the list build rowbuf_ was sized for
  std::size_t rowcap_ = 0;
  Bonds<D, H> bonds_;
  const PairList* list_ = nullptr;
  std::vector<std::uint32_t> species_;
  Traversal traversal_;
  bool by_entries_ = false;
  std::vector<std::uint32_t> row_of_;  // each entry's row (traversal by entries)
  std::uint64_t row_of_builds_ = ~std::uint64_t{0}, row_of_generation_ = ~std::uint64_t{0};
  std::uint64_t species_generation_ = ~std::uint64_t{0};
  std::vector<double> table_;
  std::uint32_t species_count_ = 0;
};

template <class E>
struct Factories {
  template <int D>
  static Component* make(const Params& p) {
    return new PairForce<D, E>(p);
  }
};

}  // namespace modmd::pair

// The whole plugin of a pair force written as evaluator E (2D and 3D):
//   MODMD_PAIR_PLUGIN(Morse, "morse", "1.0", "Morse pair potential", {modmd::param_float(...), ...})
#define MODMD_PAIR_PLUGIN(E, name, version, description, ...)                                     \
  MODMD_PLUGIN(::modmd::PluginManifest{name, ::modmd::Kind::Force, version, description, __VA_ARGS__, \
                                       &::modmd::pair::Factories<E>::make<2>,                        \
                                       &::modmd::pair::Factories<E>::make<3>})
