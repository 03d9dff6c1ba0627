#define BOOST_DLL_USE_STD_FS
#include "modmd/registry.hpp"

#include <fmt/format.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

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

// A plugin's static initializers run while its library is loaded, and may end the process
// (exit(), quick_exit()). The process then must not end with the status of a command that never
// finished: while a file is being loaded, a handler registered at the first load reports it and
// ends the process with status 2 (bad plugin) or, in a child of inspect(), silently with
// kChildEnded. (A plugin that calls _exit() cannot be caught.)
std::string g_loading;   // the file being loaded; "" between loads
bool g_child = false;    // this process is a child of inspect()
constexpr int kBadPluginStatus = 2;
constexpr int kChildEnded = 3;
extern "C" void exit_while_loading() {
  if (g_loading.empty()) return;
  if (g_child) _exit(kChildEnded);
  const std::string msg = "modmd: error: " + g_loading +
                          ": the plugin ended the process while it was being loaded (it called exit()); the "
                          "command did not run\n";
  (void)!::write(STDERR_FILENO, msg.data(), msg.size());
  _exit(kBadPluginStatus);
}
class Loading {
 public:
  explicit Loading(const fs::path& file) {
    static const bool hooked = (std::atexit(exit_while_loading), std::at_quick_exit(exit_while_loading), true);
    (void)hooked;
    g_loading = file.string();
  }
  ~Loading() { g_loading.clear(); }
  Loading(const Loading&) = delete;
  Loading& operator=(const Loading&) = delete;
};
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

fs::path PluginRegistry::file_of(const std::string& name) const {
  const auto files = candidates(name);
  if (files.empty()) {
    std::string dirs;
    for (const auto& d : path_) dirs += (dirs.empty() ? "" : ", ") + d.string();
    const char* env = std::getenv("MODMD_PLUGIN_PATH");
    throw PluginError(fmt::format("no plugin called '{0}' (looked for {1}{0}{2} in: {3})\n  MODMD_PLUGIN_PATH {4}; "
                                  "add the directory of {1}{0}{2} to it (colon separated) or to [plugins] path in the "
                                  "scene (modmd plugins and modmd describe: --plugin-path DIR)",
                                  shown(name), kPrefix, kSuffix, dirs,
                                  env ? fmt::format("is \"{}\"", shown(env)) : std::string("is not set")));
  }
  if (files.size() > 1) {
    std::string list;
    for (const auto& f : files) list += "\n    " + f.string();
    throw PluginError(fmt::format("two plugins are called '{}':{}\n  remove one or reorder the "
                                  "search path",
                                  shown(name), list));
  }
  return files.front();
}

const PluginInfo& PluginRegistry::load(const std::string& name) {
  if (auto it = loaded_.find(name); it != loaded_.end()) return it->second;
  return load_file(name, file_of(name));
}

const PluginInfo& PluginRegistry::load_file(const std::string& name, const fs::path& file) {
  const Loading loading(file);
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
                                  file.string(), shown(name), shown(m->name)));
  if (!m->make2 && !m->make3)
    throw PluginError(fmt::format("{}: provides no factory for any dimension", file.string()));
  libraries_.push_back(std::move(lib));
  return loaded_.emplace(name, PluginInfo{name, file, m}).first->second;
}

double PluginRegistry::load_timeout() {
  if (const char* env = std::getenv("MODMD_PLUGIN_TIMEOUT")) {
    char* end = nullptr;
    const double t = std::strtod(env, &end);
    if (end != env && *end == '\0' && t > 0) return t;
  }
  return 10.0;
}

namespace {
// A child of inspect_each() writes one record per plugin, in order: the index, "ok" or "error",
// the payload's length, a newline, the payload.
void write_record(int fd, std::size_t index, const std::string& status, const std::string& payload) {
  const std::string rec = fmt::format("{} {} {}\n{}", index, status, payload.size(), payload);
  for (std::size_t done = 0; done < rec.size();) {
    const ssize_t w = ::write(fd, rec.data() + done, rec.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return;
    done += static_cast<std::size_t>(w);
  }
}
// Takes the first complete record off the front of buf: whether it says "ok", and its payload.
std::optional<std::pair<bool, std::string>> take_record(std::string& buf, std::size_t& index) {
  const auto nl = buf.find('\n');
  if (nl == std::string::npos) return std::nullopt;
  std::istringstream head(buf.substr(0, nl));
  std::string status;
  std::size_t size = 0;
  if (!(head >> index >> status >> size) || buf.size() - nl - 1 < size) return std::nullopt;
  std::pair<bool, std::string> r{status == "ok", buf.substr(nl + 1, size)};
  buf.erase(0, nl + 1 + size);
  return r;
}

// Waits until fd has data or is closed (true) or the deadline passes (false).
bool wait_readable(int fd, std::chrono::steady_clock::time_point deadline) {
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r > 0) return true;
    if (r < 0 && errno != EINTR) return true;  // let read() report it
  }
}

// Reads a child's records from fd into out until the child closes the pipe (true) or sends
// nothing for `patience` (false).
template <class Records>
bool read_records(int fd, std::chrono::steady_clock::duration patience, Records& out) {
  std::string buf;
  for (;;) {
    if (!wait_readable(fd, std::chrono::steady_clock::now() + patience)) return false;
    char chunk[4096];
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;
    buf.append(chunk, static_cast<std::size_t>(n));
    std::size_t index = 0;
    while (auto rec = take_record(buf, index))
      if (index == out.size()) out.push_back({rec->first, std::move(rec->second)});
  }
}

std::string why_child_ended(bool timed_out, int status, double timeout) {
  if (timed_out)
    return fmt::format("did not finish loading within {} s (MODMD_PLUGIN_TIMEOUT); the process was killed", timeout);
  if (WIFSIGNALED(status))
    return fmt::format("crashed while being loaded (signal {}: {})", WTERMSIG(status), ::strsignal(WTERMSIG(status)));
  return "ended the process while being loaded (it called exit())";
}
}  // namespace

std::vector<PluginRegistry::Inspected> PluginRegistry::inspect_each(
    const std::vector<std::pair<std::string, fs::path>>& plugins,
    const std::function<std::string(const PluginInfo&)>& report) const {
  const double timeout = load_timeout();
  const auto patience = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(timeout));
  std::vector<Inspected> out;
  // One child loads the plugins in order and reports each; when it dies, the plugin it was
  // loading is the culprit and a new child goes on with the next.
  while (out.size() < plugins.size()) {
    const std::size_t first = out.size();
    const fs::path& file = plugins[first].second;
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0)
      throw PluginError(fmt::format("{}: cannot start a process to load it: {}", file.string(), std::strerror(errno)));
    std::fflush(nullptr);  // a child that calls exit() must not write the parent's buffers again
    const pid_t pid = ::fork();
    if (pid < 0) {
      ::close(fds[0]);
      ::close(fds[1]);
      throw PluginError(fmt::format("{}: cannot start a process to load it: {}", file.string(), std::strerror(errno)));
    }
    if (pid == 0) {
      ::close(fds[0]);
      g_child = true;
      PluginRegistry child(path_);
      for (std::size_t i = first; i < plugins.size(); ++i) {
        try {
          write_record(fds[1], i, "ok", report(child.load_file(plugins[i].first, plugins[i].second)));
        } catch (const std::exception& e) {
          write_record(fds[1], i, "error", e.what());
        }
      }
      _exit(0);
    }
    ::close(fds[1]);
    const bool timed_out = !read_records(fds[0], patience, out);
    ::close(fds[0]);
    if (timed_out) ::kill(pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (out.size() < plugins.size())
      out.push_back({false, fmt::format("{}: {}", plugins[out.size()].second.string(),
                                        why_child_ended(timed_out, status, timeout))});
  }
  return out;
}

std::string PluginRegistry::inspect(const std::string& name,
                                    const std::function<std::string(const PluginInfo&)>& report) const {
  Inspected r = inspect_each({{name, file_of(name)}}, report).front();
  if (!r.ok) throw PluginError(r.text);
  return r.text;
}

namespace {
// PluginSummary through the pipe: one field per line (line breaks in the plugin's own strings
// become blanks).
std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}
std::string summary_text(const PluginInfo& p) {
  const PluginManifest& m = *p.manifest;
  return fmt::format("{}\n{}\n{}\n{}\n{}\n{}\n{}\n", one_line(m.name), static_cast<int>(m.kind), m.make2 ? 1 : 0,
                     m.make3 ? 1 : 0, one_line(m.version), one_line(m.description), p.file.string());
}
PluginSummary summary_of(const std::string& text) {
  std::istringstream in(text);
  PluginSummary s;
  std::string kind, d2, d3, file;
  std::getline(in, s.name);
  std::getline(in, kind);
  std::getline(in, d2);
  std::getline(in, d3);
  std::getline(in, s.version);
  std::getline(in, s.description);
  std::getline(in, file);
  s.kind = static_cast<Kind>(std::stoi(kind));
  s.dim2 = d2 == "1";
  s.dim3 = d3 == "1";
  s.file = file;
  return s;
}
}  // namespace

PluginRegistry::ListResult PluginRegistry::list_all() const {
  // What a file gave, by its path, size and modification time: a process inspects each file
  // once (a scene with a misspelt plugin name lists the plugins of its kind; the scene fuzzer
  // does that for many scenes).
  struct Found {
    std::optional<PluginSummary> plugin;
    std::string failure;
  };
  static std::mutex mutex;
  static std::map<std::string, Found> found;
  const std::lock_guard lock(mutex);
  ListResult r;
  std::vector<std::string> keys;
  std::vector<std::pair<std::string, fs::path>> todo;
  for (const auto& name : available_names()) {
    fs::path file;
    try {
      file = file_of(name);
    } catch (const PluginError& e) {
      r.failures.push_back(e.what());
      continue;
    }
    std::error_code ec;
    keys.push_back(fmt::format("{}\n{}\n{}", fs::weakly_canonical(file, ec).string(), fs::file_size(file, ec),
                               fs::last_write_time(file, ec).time_since_epoch().count()));
    if (!found.count(keys.back())) todo.emplace_back(name, file);
  }
  const auto results = inspect_each(todo, summary_text);
  for (std::size_t i = 0, t = 0; i < keys.size(); ++i) {
    if (found.count(keys[i])) continue;
    Found f;
    if (results[t].ok) f.plugin = summary_of(results[t].text);
    else f.failure = results[t].text;
    ++t;
    found.emplace(keys[i], std::move(f));
  }
  for (const auto& key : keys) {
    const Found& f = found.at(key);
    if (f.plugin) r.plugins.push_back(*f.plugin);
    else r.failures.push_back(f.failure);
  }
  return r;
}

}  // namespace modmd
