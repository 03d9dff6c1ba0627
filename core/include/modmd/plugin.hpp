#pragma once
// What a plugin library exports. A plugin is a shared library named modmd-<name>.so with two
// C entry points:
//   int modmd_plugin_abi()                      -- the MODMD_ABI_VERSION it was compiled with;
//                                                 read first, nothing else is touched on mismatch
//   const modmd::PluginManifest* modmd_plugin_manifest()
// MODMD_PLUGIN(manifest) defines both. See docs/writing-plugins.md.
#include <string>
#include <vector>

#include "modmd/abi.hpp"
#include "modmd/component.hpp"
#include "modmd/params.hpp"

namespace modmd {

using Factory = Component* (*)(const Params&);

struct PluginManifest {
  std::string name;         // as written in scenes: plugin = "<name>"
  Kind kind;
  std::string version;      // the plugin's own version
  std::string description;  // one line
  std::vector<ParamSpec> params;
  Factory make2 = nullptr;  // D = 2 factory, or null if 2D is not supported
  Factory make3 = nullptr;  // D = 3
  int abi = MODMD_ABI_VERSION;
};

// factory<T>() for a class template T<int D>: one factory per dimension.
template <template <int> class T, int D>
Component* make_component(const Params& p) {
  return new T<D>(p);
}
template <template <int> class T>
constexpr Factory factory2() {
  return &make_component<T, 2>;
}
template <template <int> class T>
constexpr Factory factory3() {
  return &make_component<T, 3>;
}

}  // namespace modmd

#define MODMD_PLUGIN(...)                                                                  \
  extern "C" MODMD_EXPORT int modmd_plugin_abi() { return MODMD_ABI_VERSION; }             \
  extern "C" MODMD_EXPORT const ::modmd::PluginManifest* modmd_plugin_manifest() {         \
    static const ::modmd::PluginManifest manifest = __VA_ARGS__;                            \
    return &manifest;                                                                      \
  }
