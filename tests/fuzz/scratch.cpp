#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "harness.hpp"

namespace modmd::fuzz {
namespace {
struct Cleanup {  // removes the scratch files at exit
  std::vector<std::string> files;
  ~Cleanup() {
    for (const auto& f : files) std::filesystem::remove(f, ec);
  }
  std::error_code ec;
};
Cleanup& cleanup() {
  static Cleanup c;
  return c;
}
}  // namespace

std::string scratch_file(const char* suffix) {
  std::error_code ec;
  auto dir = std::filesystem::temp_directory_path(ec);
  if (ec) dir = "/tmp";
  auto name = (dir / ("modmd-fuzz-" + std::to_string(::getpid()) + suffix)).string();
  cleanup().files.push_back(name);
  return name;
}
}  // namespace modmd::fuzz
