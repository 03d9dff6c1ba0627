#pragma once
// Helpers for tests that build a Simulation from TOML text.
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <string>

namespace modmd::test {
inline Scene scene_from(const std::string& toml, std::vector<std::string> overrides = {}) {
  return load_scene_text(toml, "<test scene>", overrides, "");
}
}  // namespace modmd::test
