// constant-force: a uniform external force F on every particle (gravity, an electric field on
// equally charged particles, a pressure-gradient drive). A third-party modmd plugin: it only
// uses the installed SDK headers.
//
//   force on particle i   F_i = F                      (the `field` parameter, D floats)
//   potential energy      U   = - sum_i F . u_i        (u_i: the unwrapped position of i)
//
// The potential of a uniform field is not periodic, so it is evaluated at the unwrapped
// position u_i = x_i + n_i L (x_i wrapped into the box, n_i the image counters). The plugin
// asks the pipeline for image counters in requirements(); with them K + U is conserved.
// No virial contribution: r . F of an external field is not defined in a periodic box (the same
// convention as harmonic-trap), so the pressure of `thermo` is the pair pressure.
#include <cmath>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class ConstantForce final : public Force<D> {
 public:
  // The core has already checked the value against the schema below: the type, the length (D
  // entries) and that every entry is finite.
  explicit ConstantForce(const Params& p) {
    const std::vector<double> f = p.numbers("field");
    for (int a = 0; a < D; ++a) F_[a] = f[a];
  }

  // Unwrapped positions for the energy: ask for the image counters.
  Requirements requirements() const override {
    Requirements r;
    r.image = true;
    return r;
  }

  // cutoff() stays 0: a single-particle force, no neighbour list needed.

  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    // The hot loop: plain arrays, no virtual call, no allocation.
    Vec<D>* f = P.f.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < D; ++a) f[i][a] += F_[a];  // forces are added, never assigned

    // Energy only when somebody (an analyzer, the output) asked for it on this evaluation.
    if (!req.energy && !req.per_particle_energy) return;
    const Vec<D>& L = ctx.box.lengths();
    const bool img = P.has_image();  // true: requested in requirements()
    double* pe = req.per_particle_energy ? P.field(fields::energy).data() : nullptr;
    double e = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double u = 0;
      for (int a = 0; a < D; ++a) {
        const double x = P.x[i][a] + (img ? P.image[i][a] * L[a] : 0.0);
        u -= F_[a] * x;
      }
      e += u;
      if (pe) pe[i] += u;
    }
    if (req.energy) out.energy += e;
    // out.virial: no contribution (see the header comment).
  }

 private:
  Vec<D> F_{};
};
}  // namespace

// The manifest: name (must match the file name modmd-constant-force.so), kind, version, one-line
// description, parameter schema, and one factory per supported dimension.
MODMD_PLUGIN(modmd::PluginManifest{
    "constant-force", modmd::Kind::Force, "1.0",
    "uniform external force F on every particle, U = -F . x (unwrapped positions)",
    {modmd::param_floats("field", std::nullopt, "force",
                         "the force F on every particle, one entry per dimension", -1)},
    modmd::factory2<ConstantForce>(), modmd::factory3<ConstantForce>()})
