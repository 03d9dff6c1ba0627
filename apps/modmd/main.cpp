// modmd: the command line. Exit status: 0 success, 1 the run failed, 2 bad input (scene,
// options, plugins) or a run refused before it wrote anything (modmd::Refusal: files in use, a
// foreign or damaged checkpoint), 75 a run stopped by SIGINT/SIGTERM after writing its checkpoint.
#include <CLI/CLI.hpp>
#if defined(__GLIBC__) || defined(__linux__)
#include <malloc.h>
#endif

#include <unistd.h>

#include <cstdlib>

#include "commands.hpp"
#include "modmd/progress.hpp"
#include "modmd/wait_policy.hpp"

namespace modmd::app {  // isotherms.cpp
CLI::App* add_isotherms_command(CLI::App& app);
int cmd_isotherms();
}  // namespace modmd::app

namespace modmd::app {  // minkowski.cpp
CLI::App* add_minkowski_command(CLI::App& app);
int cmd_minkowski();
}  // namespace modmd::app

namespace modmd::app {  // sweep.cpp, fit.cpp
CLI::App* add_sweep_command(CLI::App& app);
int cmd_sweep();
CLI::App* add_fit_command(CLI::App& app);
int cmd_fit();
}  // namespace modmd::app

namespace modmd::app {  // compare_integrators.cpp
CLI::App* add_compare_command(CLI::App& app);
int run_compare_command();
}  // namespace modmd::app

namespace {
// modmd itself never calls exit() while a command runs; a plugin may (in its factory, in a
// step). The process must not then end with status 0 as if the command had succeeded.
bool g_command_running = false;
extern "C" void exit_before_the_end() {
  if (!g_command_running) return;
  const char msg[] = "modmd: error: the process was ended by a call to exit() before the command finished (from a "
                     "plugin?); its results are incomplete\n";
  (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
  _exit(1);
}
}  // namespace

int main(int argc, char** argv) {
  modmd::choose_wait_policy(argv);
#if defined(M_MMAP_THRESHOLD)
  // Blocks from 1 MB on always straight from the system (mmap) and back to it when freed.
  // glibc's default threshold is dynamic: after the first large block is freed it rises to
  // 32 MB, and arrays below that (10^6 particles: 8 - 24 MB each) then come from the heap,
  // which keeps memory resident after they are freed. Re-sorting replaces every particle
  // array: 10^6 LJ atoms had 306 bytes per atom of peak memory with the default, 293 with
  // this (296 with 2 MB, 296 with 4 MB).
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
#endif
  CLI::App app{"modmd: molecular dynamics of wet granular media and simple fluids, built from plugins"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("modmd ") + modmd::version_string());

  modmd::app::RunArgs run;
  auto* run_cmd = app.add_subcommand("run", "run a scene (without one: a built-in Lennard-Jones demo)");
  run_cmd->add_option("scene", run.scene, "scene file (TOML)");
  run_cmd->add_option("--set", run.overrides, "override a scene key: section.key=value (repeatable)");
  run_cmd->add_option("-o,--output", run.output, "output file (overrides [output] file)");
  run_cmd->add_flag("-q,--quiet", run.quiet, "no progress line and no summary");
  auto* rs = run_cmd->add_option("--restart", run.restart, "go on from this checkpoint file (appends to its output)");
  auto* ct = run_cmd->add_option("--continue", run.continue_,
                                 "go on with this output file from its newest checkpoint (OUTPUT.ckpt.h5 or "
                                 "OUTPUT.ckpt.prev.h5)");
  rs->excludes(ct);
  run_cmd->add_flag("--overwrite", run.overwrite, "replace an existing output file");
  run_cmd->add_option("--step-times", run.step_times,
                      "write the wall-clock time (Unix seconds) when the step loop starts and after every step "
                      "to this file, one line 'step seconds' (for benchmarks)");

  modmd::app::RunArgs val;
  auto* val_cmd = app.add_subcommand("validate", "check a scene without running it");
  val_cmd->add_option("scene", val.scene, "scene file (TOML)")->required();
  val_cmd->add_option("--set", val.overrides, "override a scene key: section.key=value");

  std::string kind;
  std::vector<std::string> plugin_path;
  const char* plugin_path_help = "also search this directory for plugins, after MODMD_PLUGIN_PATH (repeatable)";
  auto* plug_cmd = app.add_subcommand("plugins", "list the plugins in the search path");
  plug_cmd->add_option("--kind", kind, "only this kind: init, neighbours, force, integrator, thermostat, analyzer");
  plug_cmd->add_option("--plugin-path", plugin_path, plugin_path_help);

  std::string name, describe_scene;
  auto* desc_cmd = app.add_subcommand("describe", "parameters, defaults and units of a plugin (or a core section)");
  desc_cmd->add_option("name", name, "plugin name, or one of system, box, output, run, plugins")->required();
  desc_cmd->add_option("--plugin-path", plugin_path, plugin_path_help);
  desc_cmd->add_option("--scene", describe_scene, "also search the [plugins] path of this scene file (after --plugin-path)");

  auto* cmp_cmd = modmd::app::add_compare_command(app);
  auto* nb_cmd = modmd::app::add_compare_neighbours(*cmp_cmd);

  // Python tools: every argument after the verb goes to the tool (which has its own --help).
  std::vector<std::pair<std::string, CLI::App*>> tools;
  for (const auto& [verb, what] : {std::pair{"plot", "plot observables of H5MD outputs (PNG)"},
                                   std::pair{"render", "picture or movie of configurations (PNG, GIF, MP4)"},
                                   std::pair{"export", "write extended XYZ, a LAMMPS dump, GSD or VTP (ParaView) from an H5MD output"}}) {
    auto* t = app.add_subcommand(verb, what);
    t->prefix_command();
    t->set_help_flag();
    t->allow_extras();
    tools.emplace_back(verb, t);
  }

  auto* iso_cmd = modmd::app::add_isotherms_command(app);
  auto* mink_cmd = modmd::app::add_minkowski_command(app);
  auto* sweep_cmd = modmd::app::add_sweep_command(app);
  auto* fit_cmd = modmd::app::add_fit_command(app);
  bool progress = false;
  for (CLI::App* c : {run_cmd, sweep_cmd, cmp_cmd->get_subcommand("integrators")})
    c->add_flag("--progress", progress, "show the progress line on stderr also when it is not a terminal");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (progress) modmd::set_progress_mode(modmd::ProgressMode::always);
  std::atexit(exit_before_the_end);
  g_command_running = true;
  const int status = [&] {
    if (*run_cmd) return modmd::app::cmd_run(run);
    if (*val_cmd) return modmd::app::cmd_validate(val);
    if (*plug_cmd) return modmd::app::cmd_plugins(kind, plugin_path);
    if (*desc_cmd) return modmd::app::cmd_describe(name, plugin_path, describe_scene);
    if (*iso_cmd) return modmd::app::cmd_isotherms();
    if (*mink_cmd) return modmd::app::cmd_minkowski();
    if (*sweep_cmd) return modmd::app::cmd_sweep();
    if (*fit_cmd) return modmd::app::cmd_fit();
    for (auto& [verb, t] : tools)
      if (*t) return modmd::app::cmd_python_tool(verb, t->remaining());
    if (*nb_cmd) return modmd::app::cmd_compare_neighbours();
    if (*cmp_cmd) return modmd::app::run_compare_command();
    return 2;
  }();
  g_command_running = false;
  return status;
}
