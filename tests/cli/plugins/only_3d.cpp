// A trivial force with a 3D factory only: tests the "does not support dimension 2" diagnostic.
#include <modmd/plugin.hpp>

namespace {
template <int D>
class NoForce final : public modmd::Force<D> {
 public:
  explicit NoForce(const modmd::Params&) {}
  void compute(const modmd::ForceContext<D>&, const modmd::ForceRequest&, modmd::ForceResult&) override {}
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{"only-3d", modmd::Kind::Force, "0.1", "test plugin: 3D only, adds no force",
                                   {}, nullptr, modmd::factory3<NoForce>()})
