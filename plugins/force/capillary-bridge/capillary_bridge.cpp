// Hysteretic capillary bridges between wet grains (digest section 4, thesis eq. 3.6). For two
// particles of radii R_a, R_b at distance r, xi = r / (R_a + R_b); the radial force (positive =
// repulsive) of a bridged pair is
//   F(xi) = f0 [xi^-13 - (xi - 1) / ((xi0 - 1) xi0^13) - 1]
// up to rupture at xi > rupture ("harmonic": linear attraction); "constant" uses it up to xi0 and
// F = -f0 from there to rupture. Hysteresis: a bridge forms when the pair touches (xi <= 1) and
// ruptures beyond the rupture distance; an unbridged pair feels nothing. While bridged the force
// is conservative with U_b(xi) = -(R_a + R_b) int_1^xi F dxi' (U_b = 0 at contact):
//   U_b = S f0 [(xi^-12 - 1)/12 + (xi - 1)^2 / (2 c) + (xi - 1)],  c = (xi0 - 1) xi0^13,
// (constant model beyond xi0: U_b(xi0) + S f0 (xi - xi0)). A rupture, detected at the first
// accepted step beyond R_c, dissipates the stored energy (see urupture()); a bridge formed at an overlap xi < 1 starts with U_b(xi) > 0, booked as a
// negative dissipation. So kinetic + bridge + dissipated energy is conserved up to integration
// error. Bridges change only in accept() (once per accepted step).
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common/pair_bonds.hpp"

namespace {
using namespace modmd;

enum class Model { Harmonic, Constant };

struct Law {
  double f0, xi0, rupture, c, inv_c;
  // force / f0 (with 1/xi given) and potential / (S f0) as functions of xi, for both models
  template <Model M>
  double force_inv(double xi, double xinv) const {
    if (M == Model::Constant && xi > xi0) return -f0;
    const double x2 = xinv * xinv, x4 = x2 * x2, x12 = x4 * x4 * x4;
    return f0 * (x12 * xinv - (xi - 1.0) * inv_c - 1.0);
  }
  template <Model M>
  double potential(double xi, double S) const {  // U_b, zero at contact
    auto u = [&](double x) {
      const double x2 = 1.0 / (x * x), x4 = x2 * x2, x12 = x4 * x4 * x4;
      return S * f0 * ((x12 - 1.0) / 12.0 + (x - 1.0) * (x - 1.0) / (2.0 * c) + (x - 1.0));
    };
    if (M == Model::Constant && xi > xi0) return u(xi0) + S * f0 * (xi - xi0);
    return u(xi);
  }
};

template <int D>
class CapillaryBridge final : public Force<D> {
 public:
  explicit CapillaryBridge(const Params& p)
      : model_(p.string("model") == "constant" ? Model::Constant : Model::Harmonic),
        radius_(p.has("radius") ? p.number("radius") : 0.0) {
    law_.f0 = p.number("f0");
    law_.xi0 = p.has("xi0") ? p.number("xi0") : (model_ == Model::Constant ? 1.05 : 1.02);
    law_.rupture = p.number("rupture");
    if (!(law_.xi0 > 1.0)) throw ParamError("xi0", "must be > 1 (the force is -f0 at xi0, beyond contact)");
    if (!(law_.rupture > 1.0)) throw ParamError("rupture", "must be > 1 (bridges rupture beyond contact)");
    if (model_ == Model::Constant && law_.xi0 > law_.rupture)
      throw ParamError("xi0", "the constant model needs xi0 <= rupture");
    law_.c = (law_.xi0 - 1.0) * std::pow(law_.xi0, 13);
    law_.inv_c = 1.0 / law_.c;
  }

  Requirements requirements() const override {
    Requirements r;
    if (radius_ <= 0) r.fields.push_back(fields::radius);
    r.provides = {"bridges", "bridge_energy", "dissipated_energy"};
    return r;
  }
  void setup(const SetupContext<D>& ctx) override {
    double rmax = radius_;
    if (radius_ <= 0)
      for (double r : ctx.particles.field(fields::radius)) {
        if (!(r > 0)) throw std::runtime_error("every radius must be > 0");
        rmax = std::max(rmax, r);
      }
    cutoff_ = law_.rupture * 2.0 * rmax;
    dt_ = ctx.dt;
    inv_S_ = radius_ > 0 ? 0.5 / radius_ : 0.0;
  }
  double cutoff() const override { return cutoff_; }
  bool has_history() const override { return true; }

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    run<false>(ctx, req, out);
  }
  // Forms and ruptures bridges at the accepted positions, books the energies, and computes the
  // forces there, in one pass.
  void accept_and_compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    run<true>(ctx, req, out);
  }
  void accept(const ForceContext<D>& ctx) override {  // alone (not used by the pipeline)
    auto keep = ctx.particles.f;
    ForceResult r;
    run<true>(ctx, ForceRequest{}, r);
    ctx.particles.f = std::move(keep);
  }

  void bonds(const Particles<D>& P, std::vector<typename Force<D>::Bond>& out) const override {
    out.clear();
    if (!list_) return;
    const auto& on = bonds_.on();
    const PairList& L = *list_;
    if (on.size() != L.pairs()) return;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
        if (on[k]) out.push_back({static_cast<std::uint32_t>(i), L.j[k], law_.rupture * (R(P, i) + R(P, L.j[k]))});
  }

  void save_state(StateArchive& a) const override { bonds_.save(a); }
  void load_state(const StateArchive& a) override { bonds_.load(a); }

 private:
  template <bool Fused>
  void run(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    bonds_.sync(*ctx.pairs, ctx.particles);
    const bool ev = req.energy || req.virial || req.per_particle_energy;
    if (model_ == Model::Constant) {
      if (ev) return pairs<Model::Constant, true, Fused>(ctx, req, out);
      return pairs<Model::Constant, false, Fused>(ctx, req, out);
    }
    if (ev) return pairs<Model::Harmonic, true, Fused>(ctx, req, out);
    pairs<Model::Harmonic, false, Fused>(ctx, req, out);
  }
  double R(const Particles<D>& P, std::size_t i) const { return radius_ > 0 ? radius_ : P.field(fields::radius)[i]; }

  // The pair loop. Fused = true is the accepted state (accept_and_compute): bridges form and
  // rupture in the same pass that computes the forces, so each list entry's distance is computed
  // once per step; false: a trial state, the bridges as they are.
  template <Model M, bool EV, bool Fused>
  void pairs(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    list_ = &L;
    const Box<D>& box = ctx.box;
    std::uint8_t* on = bonds_.on().data();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    bonds::EnergyTally tally;
    tally.pe = EV && req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    tally.be = EV && req.energy ? P.field("bridge_energy").data() : nullptr;
    if (tally.be) std::fill(tally.be, tally.be + P.size(), 0.0);
    double* diss = Fused ? P.field("dissipated_energy").data() : nullptr;
    double* count = Fused ? P.field("bridges").data() : nullptr;
    if constexpr (Fused) begin_commit<M>(ctx);
    const double rc2 = law_.rupture * law_.rupture;
    const Vec<D>* x = P.x.data();
    Vec<D>* f = P.f.data();
    for (std::size_t i = 0; i < P.size(); ++i) {
      const std::uint32_t k0 = L.offset[i], k1 = L.offset[i + 1], kimg = L.image[i];
      const Vec<D> xi_ = x[i];
      const double Ri = rad ? rad[i] : radius_;
      Vec<D> fi{};
      for (std::uint32_t k = k0; k < k1; ++k) {
        if (!Fused && !on[k]) continue;
        const std::uint32_t j = L.j[k];
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = xi_[a] - x[j][a];
        if (k >= kimg) box.minimum_image(d);
        const double r2 = dot<D>(d, d);
        const double S = Ri + (rad ? rad[j] : radius_);
        const double S2 = S * S;
        if constexpr (Fused) {
          if (on[k]) {
            if (r2 > rc2 * S2) {  // rupture: the stored energy is lost
              const double u = urupture<M>(P, i, j, d, std::sqrt(r2), S);
              diss[i] += 0.5 * u;
              diss[j] += 0.5 * u;
              on[k] = 0;
              count[i] -= 1.0;
              count[j] -= 1.0;
              continue;
            }
          } else {
            if (r2 > S2) continue;
            on[k] = 1;  // contact: a bridge forms; an overlap's U_b > 0 appears from nothing
            const double u = law_.template potential<M>(std::sqrt(r2) / S, S);
            diss[i] -= 0.5 * u;
            diss[j] -= 0.5 * u;
            count[i] += 1.0;
            count[j] += 1.0;
          }
        } else {
          if (r2 > rc2 * S2) continue;  // ruptures at the next accepted step; no force beyond rupture
        }
        // F(xi) with xi = r / S: one square root and one division per pair (1/r), 1/S per pair
        // only for unequal radii.
        const double inv_r = 1.0 / std::sqrt(r2);
        const double r = r2 * inv_r;
        const double inv_S = rad ? 1.0 / S : inv_S_;
        const double xi = r * inv_S, xinv = S * inv_r;
        const double F = law_.template force_inv<M>(xi, xinv);
        const double sc = F * inv_r;
        for (int a = 0; a < D; ++a) {
          fi[a] += sc * d[a];
          f[j][a] -= sc * d[a];
        }
        if constexpr (EV) {
          const double u = law_.template potential<M>(xi, S);
          tally.add(i, j, u, F * r);
        }
      }
      for (int a = 0; a < D; ++a) f[i][a] += fi[a];
    }
    if constexpr (EV) tally.into(out);
  }

  // The energy a rupture takes away: the stored U_b at the middle of the step in which the pair
  // crossed R_c (from its separation speed), the formula continued past R_c. The integrator
  // applied the bridge force at the start of that step and none at its end, so this is the
  // energy actually removed from K + U_b, to O(dt^2); U_b(R_c) itself differs by O(dt).
  template <Model M>
  double urupture(const Particles<D>& P, std::size_t i, std::size_t j, const Vec<D>& d, double r, double S) const {
    double rdot = 0;
    for (int a = 0; a < D; ++a) rdot += (P.v[i][a] - P.v[j][a]) * d[a];
    rdot /= r;
    return law_.template potential<M>((r - 0.5 * rdot * dt_) / S, S);
  }
  // Before the fused pass: bonds that fell out of a rebuilt list (farther than the list radius:
  // ruptured now), and the per-particle counts after a rebuild (they change incrementally).
  template <Model M>
  void begin_commit(const ForceContext<D>& ctx) {
    auto& P = ctx.particles;
    const PairList& L = *ctx.pairs;
    const auto& on = bonds_.on();
    const double* rad = radius_ > 0 ? nullptr : P.field(fields::radius).data();
    double* diss = P.field("dissipated_energy").data();
    double* count = P.field("bridges").data();
    if (!bonds_.lost().empty()) {
      for (const auto& l : bonds_.lost()) {
        const std::uint32_t i = l.i, j = l.j;
        const double S = (rad ? rad[i] : radius_) + (rad ? rad[j] : radius_);
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = P.x[i][a] - P.x[j][a];
        ctx.box.minimum_image(d);
        const double u = urupture<M>(P, i, j, d, std::sqrt(dot<D>(d, d)), S);
        diss[i] += 0.5 * u;
        diss[j] += 0.5 * u;
      }
      bonds_.lost().clear();
    }
    if (counted_builds_ != L.builds || counted_generation_ != P.generation()) {
      std::fill(count, count + P.size(), 0.0);
      for (std::size_t i = 0; i < P.size(); ++i)
        for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
          if (on[k]) {
            count[i] += 1.0;
            count[L.j[k]] += 1.0;
          }
      counted_builds_ = L.builds;
      counted_generation_ = P.generation();
    }
  }

  Model model_;
  double radius_;
  Law law_{};
  double cutoff_ = 0, dt_ = 0, inv_S_ = 0;
  std::uint64_t counted_builds_ = ~0ull, counted_generation_ = ~0ull;
  bonds::PairBonds<D> bonds_;
  const PairList* list_ = nullptr;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "capillary-bridge", modmd::Kind::Force, "1.0",
    "hysteretic capillary bridges between wet grains (thesis eq. 3.6): form on contact, rupture beyond R_c",
    {modmd::param_string("model", "harmonic",
                         "harmonic: eq. 3.6 up to rupture (linear attraction); constant: eq. 3.6 up to xi0, then "
                         "-f0 up to rupture",
                         {"harmonic", "constant"}),
     modmd::positive(modmd::param_float("f0", 1.0, "force", "bridge force scale F0 (the force at xi0 is -f0)")),
     modmd::optional_param(modmd::param_float("xi0", std::nullopt, "",
                                              "xi = r / (R_a + R_b) where F = -f0; default 1.02 (harmonic), 1.05 "
                                              "(constant)")),
     modmd::param_float("rupture", 1.1, "", "rupture distance R_c as a multiple of R_a + R_b"),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "radius", std::nullopt, "length", "one radius for all particles instead of the radius field")))},
    modmd::factory2<CapillaryBridge>(), modmd::factory3<CapillaryBridge>()})
