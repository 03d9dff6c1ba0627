// Fuzz harness: the scene loader and its validation (modmd::load_scene_text) with --set
// overrides, then the instantiation of every component (the factories' parameter checks, what
// `modmd validate` does before the initializers run).
//
// Input: the TOML text, then any number of overrides, each introduced by a line "--set ":
//     [system]
//     dimension = 2
//     --set system.seed=3
//     --set force.0.epsilon=[1, 2]
// Only SceneError may leave the loader and the constructors; anything else aborts.
//
// Plugins come from the real built plugin directory (next to libmodmd_core). They are opened
// once with RTLD_NODELETE before fuzzing, so the registry's loads and unloads in every run only
// count references (libFuzzer's coverage counters of a plugin must never be unmapped).
// Scenes naming from-file are validated but not instantiated: its constructor reads the file
// named in the scene (fuzz_xyz and fuzz_h5md cover the readers).
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <modmd/registry.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "harness.hpp"

namespace {

void split_input(std::string_view in, std::string& toml, std::vector<std::string>& overrides) {
  constexpr std::string_view mark = "--set ";
  auto at_line_start_mark = [&](std::size_t p) { return in.substr(p, mark.size()) == mark; };
  std::size_t cut = std::string_view::npos;
  if (at_line_start_mark(0)) cut = 0;
  else if (auto p = in.find("\n--set "); p != std::string_view::npos) cut = p + 1;
  toml.assign(in.substr(0, cut == std::string_view::npos ? in.size() : cut));
  while (cut != std::string_view::npos) {
    const std::size_t b = cut + mark.size();
    const auto next = in.find("\n--set ", b);
    overrides.emplace_back(in.substr(b, next == std::string_view::npos ? std::string_view::npos : next - b));
    cut = next == std::string_view::npos ? next : next + 1;
  }
}

std::vector<void*> g_pinned;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  ::unsetenv("MODMD_PLUGIN_PATH");  // only the built-in directory (and whatever the scene names)
  for (const auto& dir : modmd::PluginRegistry::default_search_path()) {
    std::error_code ec;
    for (const auto& f : std::filesystem::directory_iterator(dir, ec)) {
      const auto name = f.path().filename().string();
      if (name.rfind("modmd-", 0) != 0 || f.path().extension() != ".so") continue;
      if (void* h = ::dlopen(f.path().c_str(), RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE)) g_pinned.push_back(h);
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string toml;
  std::vector<std::string> overrides;
  split_input(std::string_view(reinterpret_cast<const char*>(data), size), toml, overrides);
  try {
    const modmd::Scene scene = modmd::load_scene_text(toml, "fuzz.toml", overrides, "");
    // The resolved scene is what gets written into the output file (and what a restart reads):
    // it must load again.
    try {
      (void)modmd::load_scene_text(scene.resolved_toml, "fuzz-resolved.toml", {}, "");
    } catch (const modmd::SceneError& e) {
      std::fprintf(stderr, "modmd fuzz (scene): the resolved scene does not load again:\n%s\n--- resolved:\n%s\n",
                   e.what(), scene.resolved_toml.c_str());
      std::abort();
    }
    for (const auto& c : scene.components)
      if (c.plugin && c.plugin->manifest->name == "from-file") return 0;
    if (scene.settings.dimension == 2) modmd::Simulation<2> sim(scene);
    else modmd::Simulation<3> sim(scene);
  } catch (const modmd::SceneError&) {
  } catch (const std::exception& e) {
    modmd::fuzz::unexpected_exception("scene", &e);
  } catch (...) {
    modmd::fuzz::unexpected_exception("scene", nullptr);
  }
  return 0;
}
