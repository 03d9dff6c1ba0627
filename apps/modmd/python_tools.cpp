// modmd plot | render | export: thin front ends for Python tools (Debian's matplotlib and
// h5py) installed beside the binary in <prefix>/share/modmd/python. The interpreter is
// $MODMD_PYTHON, else /usr/bin/python3 (Debian's, which has the packages), else python3.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands.hpp"

namespace modmd::app {

int cmd_python_tool(const std::string& tool, const std::vector<std::string>& args) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path script = exe.parent_path().parent_path() / "share" / "modmd" / "python" / ("modmd_" + tool + ".py");
  if (ec || !fs::exists(script)) {
    std::fprintf(stderr, "modmd: error: the %s tool is missing (looked for %s)\n", tool.c_str(), script.c_str());
    return 2;
  }
  std::string python;
  if (const char* p = std::getenv("MODMD_PYTHON")) python = p;
  else if (fs::exists("/usr/bin/python3")) python = "/usr/bin/python3";
  else python = "python3";
  std::vector<std::string> argv_s{python, script.string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  execvp(python.c_str(), argv.data());
  std::fprintf(stderr, "modmd: error: cannot run %s for `modmd %s` (install python3 with python3-h5py and "
               "python3-matplotlib, or set MODMD_PYTHON)\n", python.c_str(), tool.c_str());
  return 2;
}

}  // namespace modmd::app
