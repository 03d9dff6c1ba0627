#include "commands.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <iostream>

#include <modmd/checkpoint.hpp>
#include <modmd/error.hpp>
#include <modmd/h5md.hpp>
#include <modmd/progress.hpp>
#include <modmd/run_files.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

#include "default_scene.hpp"

namespace modmd::app {

namespace {
void print_diagnostics(const SceneError& e) {
  std::fprintf(stderr, "modmd: the scene has %zu problem%s:\n", e.diagnostics.size(),
               e.diagnostics.size() == 1 ? "" : "s");
  for (const auto& d : e.diagnostics) std::fprintf(stderr, "%s: error: %s\n", d.where.c_str(), d.message.c_str());
}

Scene load(const RunArgs& a) {
  std::vector<std::string> ov = a.overrides;
  if (!a.output.empty()) ov.push_back("output.file=\"" + a.output + "\"");
  if (a.scene.empty()) return load_scene_text(default_scene, "<built-in default scene>", ov, "modmd-default.h5");
  return load_scene_file(a.scene, ov);
}

// Signals: the first SIGINT/SIGTERM asks the run to stop after the current step (checkpoint,
// output closed); a second one exits at once. SIGUSR1 asks for a checkpoint.
volatile std::sig_atomic_t g_stop = 0, g_checkpoint = 0;
extern "C" void on_stop_signal(int sig) {
  if (g_stop) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_stop = 1;
}
extern "C" void on_checkpoint_signal(int) { g_checkpoint = 1; }

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    out += c;
  }
  return out + "\"";
}

// The checkpoint `--continue OUTPUT` goes on from: the one its scene names ([output]
// checkpoint): the scene file's if one is given, else the output's own resolved scene (read
// with the output locked), else the default name.
std::filesystem::path continued_checkpoint(const RunArgs& a, const RunArgs& with_output) {
  if (!a.scene.empty()) return load(with_output).settings.checkpoint_file;
  try {
    const std::string scene = H5mdWriter::identity(a.continue_).scene;
    if (!scene.empty())
      return load_scene_text(scene, a.continue_ + ":/parameters/scene", with_output.overrides, a.continue_)
          .settings.checkpoint_file;
  } catch (const std::exception&) {  // unreadable: the run's own checks report it below
  }
  return checkpoint_name(a.continue_);
}

// The checkpoint to restart from and the scene to run it with. Without a scene file the
// checkpoint's own (resolved) scene is used, with the command line's --set overrides. A
// damaged newest checkpoint of --continue gives way to the previous one; the one chosen must
// belong to the output it continues (the pipeline checks again where a restart appends).
// `locks` gets the output of --continue before it is read.
struct Restart {
  std::filesystem::path checkpoint;
  Scene scene;
};
Restart resolve_restart(const RunArgs& a, std::vector<FileLock>& locks) {
  Restart r;
  std::vector<std::filesystem::path> candidates;
  if (!a.restart.empty()) candidates.push_back(a.restart);
  RunArgs b = a;
  if (!a.continue_.empty()) {
    locks.emplace_back(a.continue_);
    b.overrides.push_back("output.file=" + quote(a.continue_));
    const std::filesystem::path ck = continued_checkpoint(a, b);
    candidates = {ck, previous_checkpoint(ck)};
  }
  std::string errors;
  std::optional<CheckpointData> d;
  for (const auto& c : candidates) {
    try {
      d = read_checkpoint(c);  // readable, complete and intact?
      r.checkpoint = c;
      break;
    } catch (const std::exception& e) {
      errors += (errors.empty() ? "" : "; ") + std::string(e.what());
    }
  }
  if (!d) {
    if (!a.restart.empty() && std::filesystem::exists(previous_checkpoint(a.restart)))
      errors += fmt::format("; the previous checkpoint is {}", previous_checkpoint(a.restart).string());
    throw Refusal("no usable checkpoint: " + errors);
  }
  if (r.checkpoint != candidates.front())
    std::fprintf(stderr, "modmd: warning: %s; using the previous checkpoint %s\n", errors.c_str(),
                 r.checkpoint.c_str());
  if (!a.continue_.empty()) check_checkpoint_belongs(*d, r.checkpoint, a.continue_);
  if (b.scene.empty()) {
    std::vector<std::string> ov = b.overrides;
    if (a.continue_.empty() && !d->output_file.empty()) ov.push_back("output.file=" + quote(d->output_file));
    if (!a.output.empty()) ov.push_back("output.file=" + quote(a.output));  // -o: into a new file
    r.scene = load_scene_text(d->scene, r.checkpoint.string() + ":/scene", ov, d->output_file);
  } else {
    r.scene = load(b);
  }
  return r;
}
}  // namespace

int cmd_run(const RunArgs& a) {
  if (a.quiet) set_progress_mode(ProgressMode::never);  // also the packers' lines
  std::string output;
  try {
    std::filesystem::path restart;
    Scene scene;
    std::vector<FileLock> locks;  // held until the run ends: one writer per output and checkpoint
    if (!a.restart.empty() || !a.continue_.empty()) {
      Restart r = resolve_restart(a, locks);
      restart = r.checkpoint;
      scene = std::move(r.scene);
    } else {
      scene = load(a);
    }
    if (scene.settings.output_file.empty())
      throw Refusal(fmt::format("{}: [output] file is empty: the run would write nothing; name the output file "
                                "(or pass -o FILE)",
                                a.scene.empty() ? restart.string() : a.scene));
    for (auto& l : lock_run_files(scene.settings)) locks.push_back(std::move(l));
    // The built-in demo (no scene file) replaces its own modmd-default.h5; anything else needs
    // --overwrite to replace an existing output. (The pipeline checks again; here it is before
    // the initializers run.)
    const bool overwrite = a.overwrite || (a.scene.empty() && restart.empty());
    if (restart.empty()) check_new_run_files(scene.settings, overwrite);
    output = scene.settings.output_file;
    RunOptions opts;
    opts.progress = !a.quiet;
    opts.overwrite = overwrite;
    opts.stop = &g_stop;
    opts.checkpoint = &g_checkpoint;
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    std::signal(SIGUSR1, on_checkpoint_signal);
    std::signal(SIGXFSZ, SIG_IGN);  // a file-size limit: writes fail with EFBIG and are reported
    // --step-times: "step seconds" lines, the Unix time (system clock, microseconds) when the
    // loop starts (the step before the first) and after every step; written as the run goes
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> times(nullptr, &std::fclose);
    if (!a.step_times.empty()) {
      times.reset(std::fopen(a.step_times.c_str(), "w"));
      if (!times) {
        std::fprintf(stderr, "modmd: error: --step-times %s: cannot open the file for writing: %s\n",
                     a.step_times.c_str(), std::strerror(errno));
        return 2;
      }
      std::fprintf(times.get(), "# step unix_seconds (the first line: the step loop starts)\n");
      opts.on_step = [f = times.get()](std::uint64_t step) {
        const double t = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
        std::fprintf(f, "%llu %.6f\n", static_cast<unsigned long long>(step), t);
      };
    }
    const RunSummary s = run_scene(scene, opts, restart);
    if (times && (std::fflush(times.get()) != 0 || std::ferror(times.get()))) {
      std::fprintf(stderr, "modmd: error: --step-times %s: writing failed: %s\n", a.step_times.c_str(),
                   std::strerror(errno));
      return 1;
    }
    if (s.interrupted) {
      std::fprintf(stderr, "modmd: stopped by a signal after step %llu; %s\n", (unsigned long long)s.steps,
                   s.last_checkpoint.empty()
                       ? "no checkpoint was written (the scene has no output or checkpoint file)"
                       : fmt::format("checkpoint {}; go on with: modmd run --restart {}", s.last_checkpoint,
                                     s.last_checkpoint)
                             .c_str());
      return exit_interrupted;
    }
    if (!a.quiet) {
      std::printf("modmd: %llu steps of %zu particles in %.3f s (%.3g s per particle-step), %llu force evaluations, "
                  "%llu neighbour-list builds, %d thread%s\n",
                  (unsigned long long)s.steps, s.particles, s.seconds,
                  s.steps ? s.seconds / (double(s.steps) * double(s.particles)) : 0.0,
                  (unsigned long long)s.force_evaluations, (unsigned long long)s.neighbour_builds, s.threads,
                  s.threads == 1 ? "" : "s");
      std::printf("  step loop: neighbour lists %.3f s, forces %.3f s, the rest %.3f s\n", s.loop_neighbour_seconds,
                  s.loop_force_seconds, s.seconds - s.loop_neighbour_seconds - s.loop_force_seconds);
      for (const auto& [k, v] : s.last) std::printf("  %-24s %.10g\n", k.c_str(), v);
      if (!output.empty()) std::printf("  output: %s\n", output.c_str());
    }
    return 0;
  } catch (const SceneError& e) {
    print_diagnostics(e);
    return 2;
  } catch (const Refusal& e) {  // nothing was written
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    if (!output.empty() && std::filesystem::exists(output))
      std::fprintf(stderr, "modmd: %s is incomplete (attribute complete = 0)\n", output.c_str());
    return 1;
  }
}

int cmd_validate(const RunArgs& a) {
  try {
    Scene scene = load(a);
    // What a run checks before its first step, without writing anything: the factories'
    // parameter checks, the initializers (or, for a large scene, their plans) and the
    // combination checks (box size, fields, neighbours).
    const Validation v = with_dimension(scene, [&](auto d) { return Simulation<d()>(scene).validate(); });
    if (v.created)
      std::printf("%s: valid\n", a.scene.c_str());
    else
      std::printf("%s: valid (%zu particles, checked without creating them; what needs the particles themselves, "
                  "such as a cutoff taken from their radii, is checked when a run starts)\n",
                  a.scene.c_str(), v.particles);
    return 0;
  } catch (const SceneError& e) {
    print_diagnostics(e);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    return 2;
  }
}

namespace {
PluginRegistry registry_with(const std::vector<std::string>& plugin_path, const std::string& scene = "") {
  std::vector<std::filesystem::path> extra(plugin_path.begin(), plugin_path.end());
  if (!scene.empty())
    for (auto& d : scene_plugin_path(scene)) extra.push_back(d);
  return PluginRegistry(PluginRegistry::default_search_path(extra));
}
}  // namespace

int cmd_plugins(const std::string& kind, const std::vector<std::string>& plugin_path) {
  const auto list = registry_with(plugin_path).list_all();
  std::printf("%-22s %-11s %-5s %-8s %-60s %s\n", "name", "kind", "dims", "version", "description", "file");
  for (const auto& p : list.plugins) {
    if (!kind.empty() && kind != to_string(p.kind)) continue;
    const std::string dims = std::string(p.dim2 ? "2" : "") + (p.dim2 && p.dim3 ? "," : "") + (p.dim3 ? "3" : "");
    std::printf("%-22s %-11s %-5s %-8s %-60s %s\n", p.name.c_str(), to_string(p.kind), dims.c_str(), p.version.c_str(),
                p.description.c_str(), p.file.c_str());
  }
  for (const auto& f : list.failures) std::fprintf(stderr, "modmd: warning: %s\n", f.c_str());
  return 0;
}

int cmd_describe(const std::string& name, const std::vector<std::string>& plugin_path, const std::string& scene) {
  try {
    std::fputs(describe(name, registry_with(plugin_path, scene)).c_str(), stdout);
    return 0;
  } catch (const SceneError& e) {
    print_diagnostics(e);
    return 2;
  } catch (const PluginError& e) {
    std::fprintf(stderr, "modmd: %s\n", e.what());
    return 2;
  }
}

}  // namespace modmd::app
