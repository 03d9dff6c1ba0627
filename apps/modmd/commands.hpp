#pragma once
#include <string>
#include <vector>

#include <modmd/abi.hpp>

namespace CLI {
class App;
}

namespace modmd::app {
struct RunArgs {
  std::string scene;
  std::vector<std::string> overrides;
  std::string output;
  bool quiet = false;
  std::string restart;    // --restart CHECKPOINT
  std::string continue_;  // --continue OUTPUT (its newest checkpoint)
  bool overwrite = false;
  std::string step_times;  // --step-times FILE
};
// Exit status of a run stopped by SIGINT/SIGTERM after writing its checkpoint (EX_TEMPFAIL).
inline constexpr int exit_interrupted = 75;
int cmd_run(const RunArgs& a);
int cmd_validate(const RunArgs& a);
// plugin_path: --plugin-path directories, searched after MODMD_PLUGIN_PATH; scene: a scene
// file whose [plugins] path is searched after them ("" for none).
int cmd_plugins(const std::string& kind, const std::vector<std::string>& plugin_path);
int cmd_describe(const std::string& name, const std::vector<std::string>& plugin_path, const std::string& scene);
// plot, render, export: run the Python tool of that name with the remaining arguments.
int cmd_python_tool(const std::string& tool, const std::vector<std::string>& args);
// compare neighbours (compare_neighbours.cpp), registered under the `compare` verb
CLI::App* add_compare_neighbours(CLI::App& compare);
int cmd_compare_neighbours();
}  // namespace modmd::app
