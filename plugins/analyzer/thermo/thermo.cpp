// Thermodynamic observables per sample, energies per particle (LAMMPS-style normalisation):
//   kinetic_energy = K / N, potential_energy = U / N, total_energy = (K + U) / N,
//   with rotating grains (modmd/rotation.hpp) rotational_kinetic_energy = K_rot / N, and
//   total_energy = (K + K_rot + U) / N,
//   temperature = 2K / N_f with N_f = D (N - 1) (momentum removed) or D N,
//   pressure = (2K + W) / (D V), W = sum_{i<j} r_ij . F_ij  (thesis ch. 2.4; README.md).
#include <modmd/plugin.hpp>
#include <modmd/rotation.hpp>

namespace {
using namespace modmd;

template <int D>
class Thermo final : public Analyzer<D> {
 public:
  explicit Thermo(const Params& p) : remove_com_(p.boolean("remove_com_dof")) {}
  Requirements requirements() const override {
    Requirements r;
    r.energy = true;
    r.virial = true;
    return r;
  }
  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    const auto& P = ctx.particles;
    const double n = static_cast<double>(P.size());
    double twoK = 0;
    for (std::size_t i = 0; i < P.size(); ++i) twoK += dot<D>(P.v[i], P.v[i]) / P.inv_mass[i];
    const double dof = D * (remove_com_ && P.size() > 1 ? n - 1 : n);
    out.scalar("kinetic_energy", 0.5 * twoK / n, "energy");
    double K = 0.5 * twoK;
    if (rotation::present(P)) {
      const double Krot = rotation::kinetic_energy(P);
      out.scalar("rotational_kinetic_energy", Krot / n, "energy");
      K += Krot;
    }
    out.scalar("potential_energy", ctx.potential.energy / n, "energy");
    out.scalar("total_energy", (K + ctx.potential.energy) / n, "energy");
    out.scalar("temperature", twoK / dof, "energy");
    out.scalar("pressure", (twoK + ctx.potential.virial) / (D * ctx.box.volume()), "energy/length^D");
  }

 private:
  bool remove_com_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "thermo", modmd::Kind::Analyzer, "1.0",
    "kinetic, potential and total energy per particle, temperature and pressure",
    {modmd::param_bool("remove_com_dof", true,
                       "count D (N - 1) degrees of freedom (total momentum is conserved) instead of D N")},
    modmd::factory2<Thermo>(), modmd::factory3<Thermo>()})
