#pragma once
// fsync of a file or of the directory an entry is in (checkpoint.cpp, journal_vfd.cpp).
#include <fcntl.h>
#include <unistd.h>

#include <filesystem>

namespace modmd {

inline void fsync_path(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// The directory that holds `p` (after a rename or a new file in it).
inline void fsync_directory_of(const std::filesystem::path& p) {
  fsync_path(p.has_parent_path() ? p.parent_path() : std::filesystem::path("."), true);
}

}  // namespace modmd
