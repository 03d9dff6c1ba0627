#pragma once
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

namespace modmd {

// A parameter that a plugin's factory or setup rejects. The core turns it into a diagnostic
// naming the scene file, line and key, so a plugin only says which key and why.
struct ParamError : std::runtime_error {
  std::string key;
  ParamError(std::string key_, const std::string& what) : std::runtime_error(what), key(std::move(key_)) {}
};

// A run that cannot continue (non-finite values, a failing component, an I/O error).
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A run refused before it wrote anything: its files are in use by another process, an output or
// checkpoint would be replaced, the checkpoint belongs to another run or is damaged. `modmd
// run` exits with status 2 and leaves every file as it was.
struct Refusal : RunError {
  using RunError::RunError;
};

// `text` as messages show a name, key or value that came from outside (a scene, a --set, a
// file): characters that are not printable as '?', and cut after max_shown characters, with
// "..." appended, so that a 1 MB name makes a short message.
inline constexpr std::size_t max_shown = 80;
std::string shown(std::string_view text);

}  // namespace modmd
