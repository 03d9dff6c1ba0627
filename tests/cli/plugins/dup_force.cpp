// A trivial force (adds nothing) called 'dup-force'. Built into two directories to test the
// "two plugins with one name" error, and under a wrong file name for the name-mismatch error.
#include <modmd/plugin.hpp>

namespace {
template <int D>
class NoForce final : public modmd::Force<D> {
 public:
  explicit NoForce(const modmd::Params&) {}
  void compute(const modmd::ForceContext<D>&, const modmd::ForceRequest&, modmd::ForceResult&) override {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{"dup-force", modmd::Kind::Force, "0.1", "test plugin: adds no force",
                                   {modmd::param_float("strength", 0.0, "", "ignored", 0.0)},
                                   modmd::factory2<NoForce>(), modmd::factory3<NoForce>()})
