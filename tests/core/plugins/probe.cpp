// Test-only plugins that check the pipeline's contracts from the inside:
//  probe-force: throws if energy/virial is requested on a step not divisible by `energy_every`,
//    at a trial stage, or if a final-stage compute is not preceded by exactly one accept() at
//    the same step; adds energy 1 per energy-computing evaluation so the test can see it happen.
//    Its unused key `horizon` is a float >= 0 that may be infinite (allow_infinite).
//  probe-integrator: a multi-stage integrator (three trial evaluations, then the final one;
//    explicit Euler update) to exercise Stage::Trial.
#include <modmd/plugin.hpp>
#include <string>

namespace {
using namespace modmd;

template <int D>
class ProbeForce final : public Force<D> {
 public:
  explicit ProbeForce(const Params& p) : every_(static_cast<std::uint64_t>(p.integer("energy_every"))) {}
  bool has_history() const override { return true; }
  void accept(const ForceContext<D>& ctx) override {
    if (accepted_ == ctx.step && any_) throw std::runtime_error("accept called twice in one step");
    accepted_ = ctx.step;
    any_ = true;
  }
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    if (!req.final_stage && (req.energy || req.virial)) throw std::runtime_error("energy asked at a trial stage");
    if (req.final_stage && (!any_ || accepted_ != ctx.step))
      throw std::runtime_error("final stage without accept at step " + std::to_string(ctx.step));
    if ((req.energy || req.virial) && ctx.step % every_ != 0)
      throw std::runtime_error("energy asked on unsampled step " + std::to_string(ctx.step));
    if (req.energy) out.energy += 1.0;
  }

 private:
  std::uint64_t every_;
  std::uint64_t accepted_ = 0;
  bool any_ = false;
};

template <int D>
class ProbeIntegrator final : public Integrator<D> {
 public:
  explicit ProbeIntegrator(const Params& p) : dt_(p.number("dt")) {}
  double dt() const override { return dt_; }
  void step(StepContext<D>& ctx) override {
    for (int s = 0; s < 3; ++s) ctx.forces.evaluate(Stage::Trial);
    auto& P = ctx.particles;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (int k = 0; k < D; ++k) {
        P.x[i][k] += dt_ * P.v[i][k];
        P.v[i][k] += dt_ * P.inv_mass[i] * P.f[i][k];
      }
    ctx.forces.evaluate(Stage::Final);
  }

 private:
  double dt_;
};
}  // namespace

// Two manifests from one source: the build compiles it twice with PROBE_KIND set.
#if PROBE_KIND == 1
MODMD_PLUGIN(modmd::PluginManifest{"probe-force", modmd::Kind::Force, "0", "test probe",
                                   {modmd::param_int("energy_every", 1, "allowed sampling period", 1),
                                    modmd::allow_infinite(modmd::param_float(
                                        "horizon", 1.0, "", "unused: a float that may be infinite", 0.0))},
                                   modmd::factory2<ProbeForce>(), modmd::factory3<ProbeForce>()})
#else
MODMD_PLUGIN(modmd::PluginManifest{"probe-integrator", modmd::Kind::Integrator, "0", "test probe",
                                   {modmd::param_float("dt", 0.001, "time", "step")},
                                   modmd::factory2<ProbeIntegrator>(), modmd::factory3<ProbeIntegrator>()})
#endif
