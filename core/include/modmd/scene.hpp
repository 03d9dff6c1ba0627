#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "modmd/component.hpp"
#include "modmd/dimension.hpp"
#include "modmd/params.hpp"
#include "modmd/registry.hpp"
#include "modmd/units.hpp"

namespace modmd {

// One problem found in a scene: where (file:line:column, or the --set option) and what.
struct Diagnostic {
  std::string where;
  std::string message;
};
struct SceneError : std::runtime_error {
  std::vector<Diagnostic> diagnostics;
  explicit SceneError(std::vector<Diagnostic> d);
};

// One [[init]], [neighbours], [[force]], [integrator], [thermostat] or [[analyzer]] entry after
// validation: which plugin, its resolved parameters, and where it stands in the scene.
struct ComponentSpec {
  Kind kind;
  std::string label;   // "force[0] (lennard-jones)"
  std::string where;   // file:line:column of its table
  const PluginInfo* plugin = nullptr;
  Params params;
  std::uint64_t every = 1;  // analyzers: sample every N steps (step 0 included)
  std::map<std::string, std::string> key_where;  // file:line:column of each key given
};

struct SceneSettings {
  int dimension = 3;
  std::uint64_t seed = 0;
  std::optional<std::vector<double>> box_lengths;
  std::vector<bool> box_periodic;
  std::string output_file;  // "" = no output
  std::uint64_t trajectory_every = 0;
  bool write_velocities = true;
  std::string author;
  std::vector<std::string> frame_fields;  // per-particle fields written with each frame
  std::optional<PhysicalUnits> units;      // [output] units; absent: the trajectory stays in reduced units
  std::uint64_t checkpoint_every = 0;  // steps; 0: none
  double checkpoint_seconds = 0;       // wall time; 0: off
  std::string checkpoint_file;         // "" when there is no output file and none was named
  std::uint64_t steps = 0;
  int threads = 0;  // [run] threads; 0: not given (OMP_NUM_THREADS, else 1: modmd::resolve_threads)
  bool balance_measured = false;  // [run] balance = "measured" (modmd::RowSplit)
  std::optional<double> max_temperature;  // [run] divergence guard; absent: the default bound (core/src/guard.hpp)
  double max_energy_drift = 0;            // [run] divergence guard on the total energy; 0: off
  std::vector<std::filesystem::path> plugin_path;
};

// "run.h5" -> "run.ckpt.h5": where checkpoints of that output go unless [output] checkpoint says.
std::string checkpoint_name(const std::string& output_file);

// A validated scene: every key checked against the core's and each plugin's schema, defaults
// filled in. `resolved_toml` is the scene as it will run (after --set and defaults).
struct Scene {
  std::string source;  // file name used in messages
  SceneSettings settings;
  std::vector<ComponentSpec> components;
  std::string resolved_toml;
  std::shared_ptr<PluginRegistry> registry;  // keeps the plugin libraries loaded

  const ComponentSpec* find(Kind k) const;
  std::vector<const ComponentSpec*> all(Kind k) const;
};

// Parses, overrides (--set section.key=value) and validates. Throws SceneError listing every
// problem found. `source_name` labels messages; `default_output` is used when [output] has no
// file key.
Scene load_scene_text(const std::string& text, const std::string& source_name,
                      const std::vector<std::string>& overrides, const std::string& default_output);
Scene load_scene_file(const std::filesystem::path& file, const std::vector<std::string>& overrides);

// Scene files are regular files of at most this size (input_file.hpp): a FIFO, a device or a
// directory is refused before anything is read.
inline constexpr std::size_t max_scene_bytes = std::size_t{16} << 20;
// The text of a scene file; SceneError naming the file if it cannot be read.
std::string read_scene_file(const std::filesystem::path& file);
// The directories of the scene file's [plugins] path, as load_scene_file resolves them
// (relative to the scene file), without loading anything else of the scene: `modmd describe
// --scene`. SceneError if the file cannot be read or [plugins] is malformed.
std::vector<std::filesystem::path> scene_plugin_path(const std::filesystem::path& file);

// The core's own sections: their keys, for validation, docs and `modmd describe`, and the
// function that validates the section against them and reads it into the scene (scene.cpp). A
// scene's core sections are loaded in the table's order, before its components.
struct SceneLoad;  // the state of one scene being loaded (scene.cpp)
struct CoreSection {
  std::string name;
  std::string doc;
  std::vector<ParamSpec> keys;
  void (*load)(SceneLoad&) = nullptr;
};
const std::vector<CoreSection>& core_sections();

// The key every [[analyzer]] table has besides its plugin's: sample every N steps.
inline constexpr std::int64_t default_analyzer_every = 100;
const ParamSpec& analyzer_every();

std::string format_value(const ParamValue& v);

// What `modmd describe NAME` prints: the keys of the core section NAME, else the plugin's
// description and parameters (loaded in a child process, PluginRegistry::inspect; PluginError
// if it cannot be).
std::string describe(const std::string& name, const PluginRegistry& registry);

// with_dimension (modmd/dimension.hpp) for the scene's [system] dimension, e.g.
// with_dimension(scene, [&](auto d) { return Simulation<d()>(scene).validate(); }).
template <class F>
decltype(auto) with_dimension(const Scene& scene, F&& f) {
  return with_dimension(scene.settings.dimension, std::forward<F>(f));
}

}  // namespace modmd
