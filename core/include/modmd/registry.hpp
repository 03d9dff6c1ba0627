#pragma once
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "modmd/plugin.hpp"

namespace modmd {

struct PluginError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct PluginInfo {
  std::string name;
  std::filesystem::path file;
  const PluginManifest* manifest = nullptr;
};

// The x86-64 instruction-set levels whose plugin builds this processor runs, widest first
// ("x86-64-v4", "x86-64-v3"; the portable build, in the directory itself, always runs and is
// not listed). MODMD_SIMD = portable | x86-64-v3 | x86-64-v4 caps the level, MODMD_NO_AVX512=1
// caps it at x86-64-v3 (docs/writing-plugins.md).
std::vector<std::string> simd_levels();

// Finds plugins by file name (modmd-<name>.so) in a list of directories and loads only those
// asked for. A plugin built per instruction-set level has its wider builds in subdirectories
// named after the level (x86-64-v4/modmd-<name>.so); the widest that simd_levels() allows is
// loaded. Libraries stay loaded as long as the registry lives: destroy every component first.
class PluginRegistry {
 public:
  explicit PluginRegistry(std::vector<std::filesystem::path> search_path);
  ~PluginRegistry();
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  // The directory of the built-in plugins: <dir of libmodmd_core>/modmd/plugins.
  static std::filesystem::path builtin_dir();
  // built-in dir, then MODMD_PLUGIN_PATH (colon separated), then `extra` (from the scene).
  static std::vector<std::filesystem::path> default_search_path(
      const std::vector<std::filesystem::path>& extra = {});

  const std::vector<std::filesystem::path>& search_path() const { return path_; }

  // Loads and checks the plugin called `name`; throws PluginError explaining what is wrong
  // (not found, two files with that name, not a modmd plugin, ABI mismatch, name mismatch).
  const PluginInfo& load(const std::string& name);
  // Names of the plugin files present (without loading anything).
  std::vector<std::string> available_names() const;

  // Loads every plugin file in the search path; failures are collected, not thrown.
  struct ScanResult {
    std::vector<PluginInfo> plugins;
    std::vector<std::string> failures;  // "file: reason"
  };
  ScanResult scan_all();

 private:
  std::vector<std::filesystem::path> candidates(const std::string& name) const;
  const PluginInfo& load_file(const std::string& name, const std::filesystem::path& file);

  struct Library;
  std::vector<std::filesystem::path> path_;
  std::map<std::string, PluginInfo> loaded_;
  std::vector<std::unique_ptr<Library>> libraries_;
};

}  // namespace modmd
