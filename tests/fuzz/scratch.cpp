#include <unistd.h>

#include <filesystem>
#include <string>

#include "harness.hpp"

namespace modmd::fuzz {
std::string scratch_file(const char* suffix) {
  std::error_code ec;
  auto dir = std::filesystem::temp_directory_path(ec);
  if (ec) dir = "/tmp";
  return (dir / ("modmd-fuzz-" + std::to_string(::getpid()) + suffix)).string();
}
}  // namespace modmd::fuzz
