#pragma once
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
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

// What a listing shows of a plugin (`modmd plugins`, the plugins of a kind in a message), read
// in a child process (PluginRegistry::inspect).
struct PluginSummary {
  std::string name;
  Kind kind = Kind::Force;
  bool dim2 = false, dim3 = false;
  std::string version, description;
  std::filesystem::path file;
};

// Finds plugins by file name (modmd-<name>.so) in a list of directories and loads only those
// asked for. Libraries stay loaded as long as the registry lives: destroy every component first.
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

  // Loads the plugin `name` in a child process and returns what report(info) returned there, so
  // that a plugin that crashes, aborts, hangs or ends the process while it is loaded cannot take
  // the caller with it. PluginError, naming the file, for everything load() refuses and for a
  // child that dies, takes longer than load_timeout() or ends without reporting.
  std::string inspect(const std::string& name, const std::function<std::string(const PluginInfo&)>& report) const;
  // Every plugin file in the search path, inspected in a child process; failures are collected
  // ("file: reason"), not thrown.
  struct ListResult {
    std::vector<PluginSummary> plugins;
    std::vector<std::string> failures;
  };
  ListResult list_all() const;
  // Seconds a child of inspect() may take: MODMD_PLUGIN_TIMEOUT if set (a number > 0), else 10.
  static double load_timeout();

 private:
  std::vector<std::filesystem::path> candidates(const std::string& name) const;
  // The one file of plugin `name` in the search path; PluginError if there is none or several.
  std::filesystem::path file_of(const std::string& name) const;
  // inspect() for several plugins: what report returned for each, or the error message.
  struct Inspected {
    bool ok = false;
    std::string text;
  };
  std::vector<Inspected> inspect_each(const std::vector<std::pair<std::string, std::filesystem::path>>& plugins,
                                      const std::function<std::string(const PluginInfo&)>& report) const;
  const PluginInfo& load_file(const std::string& name, const std::filesystem::path& file);

  struct Library;
  std::vector<std::filesystem::path> path_;
  std::map<std::string, PluginInfo> loaded_;
  std::vector<std::unique_ptr<Library>> libraries_;
};

}  // namespace modmd
