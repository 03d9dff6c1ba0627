#pragma once
#include <string>
#include <vector>

#include <modmd/abi.hpp>

namespace modmd::app {
struct RunArgs {
  std::string scene;
  std::vector<std::string> overrides;
  std::string output;
  bool quiet = false;
};
int cmd_run(const RunArgs& a);
int cmd_validate(const RunArgs& a);
int cmd_plugins(const std::string& kind);
int cmd_describe(const std::string& name);
}  // namespace modmd::app
