// A plugin built "against another core": modmd_plugin_abi() reports MODMD_ABI_VERSION + 1000.
// The two entry points are written by hand instead of MODMD_PLUGIN. The loader must read the ABI
// first and touch nothing else on a mismatch, so the manifest function aborts if ever called.
#include <cstdio>
#include <cstdlib>
#include <modmd/plugin.hpp>

extern "C" MODMD_EXPORT int modmd_plugin_abi() { return MODMD_ABI_VERSION + 1000; }

extern "C" MODMD_EXPORT const ::modmd::PluginManifest* modmd_plugin_manifest() {
  std::fprintf(stderr, "abi-mismatch: modmd_plugin_manifest() called despite the ABI mismatch\n");
  std::abort();
}
