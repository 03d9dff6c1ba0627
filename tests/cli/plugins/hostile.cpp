// Plugins that misbehave while their library is loaded (a static initializer), before modmd
// can call anything in them: for tests/cli/plugin_loading.py, where `modmd plugins` and
// `modmd describe` must survive them and `modmd run` must not report success.
// MODMD_HOSTILE: 1 crash (SIGSEGV), 2 abort(), 3 hang (sleeps until killed), 4 exit(0).
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <modmd/plugin.hpp>

namespace {
struct MisbehaveWhenLoaded {
  MisbehaveWhenLoaded() {
#if MODMD_HOSTILE == 1
    std::raise(SIGSEGV);
#elif MODMD_HOSTILE == 2
    std::abort();
#elif MODMD_HOSTILE == 3
    for (;;) ::pause();
#else
    std::exit(0);
#endif
  }
} const misbehave_when_loaded;

template <int D>
class NoForce final : public modmd::Force<D> {
 public:
  explicit NoForce(const modmd::Params&) {}
  void compute(const modmd::ForceContext<D>&, const modmd::ForceRequest&, modmd::ForceResult&) override {}
};

#if MODMD_HOSTILE == 1
constexpr const char* kName = "hostile-crash";
#elif MODMD_HOSTILE == 2
constexpr const char* kName = "hostile-abort";
#elif MODMD_HOSTILE == 3
constexpr const char* kName = "hostile-hang";
#else
constexpr const char* kName = "hostile-exit";
#endif
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{kName, modmd::Kind::Force, "0.1", "test plugin: misbehaves when loaded", {},
                                   modmd::factory2<NoForce>(), modmd::factory3<NoForce>()})
