#include "modmd/input_file.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace modmd {

namespace {
const char* file_type(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "a special file";
}
std::string mode_problem(mode_t mode) {
  return S_ISREG(mode) ? std::string() : fmt::format("is {}, not a regular file", file_type(mode));
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};
}  // namespace

std::string cannot_open_message(const std::filesystem::path& file, const std::string& why) {
  std::string where;
  if (file.is_relative()) {
    std::error_code ec;
    const std::filesystem::path cwd = std::filesystem::current_path(ec);
    if (!ec) where = " (relative to the working directory " + cwd.string() + ")";
  }
  return "cannot open '" + file.string() + "'" + where + ": " + why;
}

std::string input_file_problem(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return std::strerror(errno);
  return mode_problem(st.st_mode);
}

std::string read_input_file(const std::filesystem::path& file, std::size_t max_bytes) {
  if (const std::string p = input_file_problem(file); !p.empty()) throw std::runtime_error(p);
  const Fd fd(::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) throw std::runtime_error(std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) throw std::runtime_error(std::strerror(errno));
  if (const std::string p = mode_problem(st.st_mode); !p.empty()) throw std::runtime_error(p);
  auto too_long = [&](const std::string& size) {
    return std::runtime_error(fmt::format("is {} bytes long; the limit is {} bytes", size, max_bytes));
  };
  if (static_cast<std::size_t>(st.st_size) > max_bytes) throw too_long(std::to_string(st.st_size));
  std::string data(static_cast<std::size_t>(st.st_size) + 1, '\0');  // one more: a file that grew shows
  std::size_t got = 0;
  for (;;) {
    if (got == data.size()) {
      if (got > max_bytes) throw too_long("over " + std::to_string(max_bytes));
      data.resize(std::min(max_bytes + 1, 2 * data.size()));
    }
    const ssize_t r = ::read(fd.get(), data.data() + got, data.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw std::runtime_error(fmt::format("reading failed: {}", std::strerror(errno)));
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  data.resize(got);
  return data;
}

}  // namespace modmd
