#define BOOST_DLL_USE_STD_FS
#include "modmd/registry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <set>

namespace fs = std::filesystem;

namespace modmd {

namespace {
constexpr const char* kPrefix = "modmd-";
constexpr const char* kSuffix = ".so";

std::optional<std::string> plugin_name_of(const fs::path& file) {
  const std::string f = file.filename().string();
  const std::string pre = kPrefix, suf = kSuffix;
  if (f.size() <= pre.size() + suf.size()) return std::nullopt;
  if (f.compare(0, pre.size(), pre) != 0) return std::nullopt;
  if (f.compare(f.size() - suf.size(), suf.size(), suf) != 0) return std::nullopt;
  return f.substr(pre.size(), f.size() - pre.size() - suf.size());
}
}  // namespace

std::vector<std::string> simd_levels() {
  std::vector<std::string> levels;
#if defined(__x86_64__) && defined(__GNUC__)
  const char* cap = std::getenv("MODMD_SIMD");
  const std::string c = cap ? cap : "";
  const char* no512 = std::getenv("MODMD_NO_AVX512");
  const bool avx512_off = (no512 && *no512 && *no512 != '0') || c == "x86-64-v3" || c == "portable";
  __builtin_cpu_init();
  if (c == "portable") return levels;
  if (!avx512_off && __builtin_cpu_supports("x86-64-v4")) levels.emplace_back("x86-64-v4");
  if (__builtin_cpu_supports("x86-64-v3")) levels.emplace_back("x86-64-v3");
#endif
  return levels;
}

struct PluginRegistry::Library {
  boost::dll::shared_library lib;
};

PluginRegistry::PluginRegistry(std::vector<fs::path> search_path) : path_(std::move(search_path)) {}
PluginRegistry::~PluginRegistry() = default;

fs::path PluginRegistry::builtin_dir() {
  // Location of libmodmd_core itself: works from the build tree and from an install alike.
  const fs::path core = boost::dll::this_line_location();
  return core.parent_path() / "modmd" / "plugins";
}

std::vector<fs::path> PluginRegistry::default_search_path(const std::vector<fs::path>& extra) {
  std::vector<fs::path> p{builtin_dir()};
  if (const char* env = std::getenv("MODMD_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = std::min(s.find(':', start), s.size());
      if (end > start) p.emplace_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  for (const auto& e : extra) p.push_back(e);
  return p;
}

std::vector<fs::path> PluginRegistry::candidates(const std::string& name) const {
  std::vector<fs::path> out;
  std::set<fs::path> seen;
  static const std::vector<std::string> levels = simd_levels();
  for (const auto& dir : path_) {
    std::error_code ec;
    const std::string file = std::string(kPrefix) + name + kSuffix;
    fs::path f = dir / file;
    if (!fs::exists(f, ec)) continue;
    for (const auto& level : levels)  // the widest build this processor runs
      if (fs::exists(dir / level / file, ec)) {
        f = dir / level / file;
        break;
      }
    const fs::path canon = fs::weakly_canonical(f, ec);
    if (seen.insert(canon).second) out.push_back(f);  // the same directory listed twice is fine
  }
  return out;
}

std::vector<std::string> PluginRegistry::available_names() const {
  std::set<std::string> names;
  for (const auto& dir : path_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (auto n = plugin_name_of(e.path())) names.insert(*n);
  }
  return {names.begin(), names.end()};
}

const PluginInfo& PluginRegistry::load(const std::string& name) {
  if (auto it = loaded_.find(name); it != loaded_.end()) return it->second;
  const auto files = candidates(name);
  if (files.empty()) {
    std::string dirs;
    for (const auto& d : path_) dirs += (dirs.empty() ? "" : ", ") + d.string();
    throw PluginError(fmt::format("no plugin called '{}' (looked for {}{}{} in: {})", name, kPrefix,
                                  name, kSuffix, dirs));
  }
  if (files.size() > 1) {
    std::string list;
    for (const auto& f : files) list += "\n    " + f.string();
    throw PluginError(fmt::format("two plugins are called '{}':{}\n  remove one or reorder the "
                                  "search path",
                                  name, list));
  }
  return load_file(name, files.front());
}

const PluginInfo& PluginRegistry::load_file(const std::string& name, const fs::path& file) {
  auto lib = std::make_unique<Library>();
  try {
    lib->lib.load(file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw PluginError(fmt::format("{}: cannot be loaded: {}", file.string(), e.what()));
  }
  if (!lib->lib.has("modmd_plugin_abi") || !lib->lib.has("modmd_plugin_manifest"))
    throw PluginError(fmt::format(
        "{}: not a modmd plugin (it exports no modmd_plugin_abi/modmd_plugin_manifest)", file.string()));
  const int abi = lib->lib.get<int()>("modmd_plugin_abi")();
  if (abi != MODMD_ABI_VERSION)
    throw PluginError(fmt::format("{}: built against modmd core ABI version {}, this core has ABI "
                                  "version {}; rebuild the plugin against this modmd",
                                  file.string(), abi, MODMD_ABI_VERSION));
  const PluginManifest* m = lib->lib.get<const PluginManifest*()>("modmd_plugin_manifest")();
  if (!m) throw PluginError(fmt::format("{}: returned no manifest", file.string()));
  if (m->name != name)
    throw PluginError(fmt::format("{}: the file name says '{}' but its manifest says '{}'",
                                  file.string(), name, m->name));
  if (!m->make2 && !m->make3)
    throw PluginError(fmt::format("{}: provides no factory for any dimension", file.string()));
  libraries_.push_back(std::move(lib));
  return loaded_.emplace(name, PluginInfo{name, file, m}).first->second;
}

PluginRegistry::ScanResult PluginRegistry::scan_all() {
  ScanResult r;
  for (const auto& name : available_names()) {
    try {
      r.plugins.push_back(load(name));
    } catch (const PluginError& e) {
      r.failures.push_back(e.what());
    }
  }
  return r;
}

}  // namespace modmd
