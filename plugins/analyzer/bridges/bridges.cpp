// Observables of bonded pair forces (capillary-bridge and its relatives), per particle:
//   bridges_per_particle   mean number of bridges of a particle (2 x bridges / N)
//   bridge_energy          sum of the stored bridge potentials U_b / N (the "bridge_energy" field)
//   dissipated_energy      cumulative energy lost in ruptures (and gained at formation) / N
//   energy_balance         (K + U_b + E_dissipated) / N: conserved without external drive
//   bridge_length_histogram  distribution of r / r_rupture over the bridges (vector; its bin
//                          centres are bridge_length_bins), normalised to unit area
// The fields are filled by the force; this analyzer only reads them (and Force::bonds).
#include <cmath>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class Bridges final : public Analyzer<D> {
 public:
  explicit Bridges(const Params& p)
      : bins_(static_cast<std::size_t>(p.integer("bins"))), lo_(p.number("histogram_from")) {
    if (!(lo_ < 1.0)) throw ParamError("histogram_from", "must be < 1 (the histogram ends at the rupture length)");
  }
  Requirements requirements() const override {
    Requirements r;
    r.fields = {"bridges", "bridge_energy", "dissipated_energy"};
    r.energy = true;  // the force fills bridge_energy on energy steps
    return r;
  }
  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    const auto& P = ctx.particles;
    const double n = static_cast<double>(P.size());
    double count = 0, ub = 0, diss = 0, K = 0;
    const auto& c = P.field("bridges");
    const auto& b = P.field("bridge_energy");
    const auto& e = P.field("dissipated_energy");
    for (std::size_t i = 0; i < P.size(); ++i) {
      count += c[i];
      ub += b[i];
      diss += e[i];
      K += 0.5 * dot<D>(P.v[i], P.v[i]) / P.inv_mass[i];
    }
    out.scalar("bridges_per_particle", count / n, "");
    out.scalar("bridge_energy", ub / n, "energy");
    out.scalar("dissipated_energy", diss / n, "energy");
    out.scalar("energy_balance", (K + ub + diss) / n, "energy");

    std::vector<double> h(bins_, 0.0), centres(bins_);
    const double w = (1.0 - lo_) / static_cast<double>(bins_);
    std::size_t total = 0;
    for (const Force<D>* f : ctx.forces) {
      f->bonds(P, bonds_);
      for (const auto& bd : bonds_) {
        Vec<D> d;
        for (int a = 0; a < D; ++a) d[a] = P.x[bd.i][a] - P.x[bd.j][a];
        ctx.box.minimum_image(d);
        const double q = std::sqrt(dot<D>(d, d)) / bd.rupture;
        const auto k = static_cast<std::ptrdiff_t>(std::floor((q - lo_) / w));
        if (k >= 0 && k < static_cast<std::ptrdiff_t>(bins_)) h[static_cast<std::size_t>(k)] += 1.0;
        ++total;
      }
    }
    for (std::size_t k = 0; k < bins_; ++k) {
      centres[k] = lo_ + (static_cast<double>(k) + 0.5) * w;
      if (total) h[k] /= static_cast<double>(total) * w;
    }
    out.vector("bridge_length_histogram", h, "");
    if (!wrote_bins_) {
      out.vector("bridge_length_bins", centres, "");
      wrote_bins_ = true;
    }
  }
  void save_state(StateArchive& a) const override { a.put_count("wrote_bins", wrote_bins_ ? 1 : 0); }
  void load_state(const StateArchive& a) override { wrote_bins_ = a.count("wrote_bins") != 0; }

 private:
  std::size_t bins_;
  double lo_;
  bool wrote_bins_ = false;
  std::vector<typename Force<D>::Bond> bonds_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "bridges", modmd::Kind::Analyzer, "1.0",
    "bridges per particle, bridge and dissipated energy, energy balance, bridge-length histogram",
    {modmd::param_int("bins", 20, "bins of the bridge-length histogram", 1, 100000),
     modmd::param_float("histogram_from", 0.85, "",
                        "the histogram covers r / r_rupture from this value to 1 (contact is 1 / rupture)")},
    modmd::factory2<Bridges>(), modmd::factory3<Bridges>()})
