// Deliberately bad plugins for tests/cli/bad_plugins.py: each misbehaves from step `at_step` on
// in one way (`mode`), so the run must stop with an error naming the component and the step.
//   misbehaving-force       mode = "throw"          compute throws std::runtime_error
//                                  "nan"            compute returns a NaN force on one particle
//                                  "nan-energy"     compute returns a NaN energy when asked for one
//                                  "missing-field"  declares no requirements but reads the
//                                                   per-particle field "charge", which nobody provides
//                                  "exit"           compute calls exit(0)
//   misbehaving-thermostat  mode = "throw" | "nan"  apply throws / sets a NaN velocity
#include <cmath>
#include <cstdlib>
#include <limits>
#include <modmd/plugin.hpp>
#include <stdexcept>
#include <string>

namespace {
using namespace modmd;

template <int D>
class MisbehavingForce final : public Force<D> {
 public:
  explicit MisbehavingForce(const Params& p) : mode_(p.string("mode")), at_(static_cast<std::uint64_t>(p.integer("at_step"))) {}
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    if (ctx.step < at_) return;
    if (mode_ == "throw") throw std::runtime_error("deliberate failure (misbehaving-force, mode = \"throw\")");
    if (mode_ == "nan" && ctx.particles.size() > 0) ctx.particles.f[0][0] = std::numeric_limits<double>::quiet_NaN();
    if (mode_ == "nan-energy" && req.energy) out.energy += std::numeric_limits<double>::quiet_NaN();
    if (mode_ == "missing-field") {
      const auto& q = ctx.particles.field("charge");  // not declared in requirements()
      if (!q.empty()) ctx.particles.f[0][0] += q[0];
    }
    if (mode_ == "exit") std::exit(0);
  }

 private:
  std::string mode_;
  std::uint64_t at_;
};

template <int D>
class MisbehavingThermostat final : public Thermostat<D> {
 public:
  explicit MisbehavingThermostat(const Params& p)
      : mode_(p.string("mode")), at_(static_cast<std::uint64_t>(p.integer("at_step"))) {}
  void apply(ThermostatContext<D>& ctx) override {
    if (ctx.step < at_) return;
    if (mode_ == "throw") throw std::runtime_error("deliberate failure (misbehaving-thermostat, mode = \"throw\")");
    if (mode_ == "nan" && ctx.particles.size() > 0) ctx.particles.v[0][0] = std::numeric_limits<double>::quiet_NaN();
  }

 private:
  std::string mode_;
  std::uint64_t at_;
};
}  // namespace

#ifdef MODMD_MISBEHAVING_THERMOSTAT
MODMD_PLUGIN(PluginManifest{"misbehaving-thermostat", Kind::Thermostat, "0.1",
                            "test plugin: a thermostat that throws or returns NaN velocities",
                            {param_string("mode", "throw", "how to misbehave", {"throw", "nan"}),
                             param_int("at_step", 3, "first step that misbehaves", 0)},
                            factory2<MisbehavingThermostat>(), factory3<MisbehavingThermostat>()})
#else
MODMD_PLUGIN(PluginManifest{"misbehaving-force", Kind::Force, "0.1",
                            "test plugin: a force that throws, returns NaN, reads an undeclared field or calls exit(0)",
                            {param_string("mode", "throw", "how to misbehave", {"throw", "nan", "nan-energy", "missing-field", "exit"}),
                             param_int("at_step", 3, "first step that misbehaves (0: the initial force evaluation)", 0)},
                            factory2<MisbehavingForce>(), factory3<MisbehavingForce>()})
#endif
