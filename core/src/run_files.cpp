// The files of a run: locks (one writer per output and checkpoint), the checks before a new run
// replaces files, and whether a checkpoint belongs to the output it would continue.
#include "modmd/run_files.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <random>
#include <thread>

#include "modmd/error.hpp"
#include "modmd/h5md.hpp"

namespace modmd {
namespace fs = std::filesystem;

// Released in this order: the lock file is removed while the lock is still held, so a process
// that opened it just before gets a file that is no longer the lock file's (it checks, below).
struct FileLock::Held {
  std::string path;
  int fd;
  ~Held() {
    ::unlink(path.c_str());
    ::close(fd);
  }
};

namespace {

// The pid the holder wrote into the lock file (it writes it right after taking the lock: a
// few tries).
std::string holder_of(int fd) {
  for (int attempt = 0; attempt < 20; ++attempt) {
    char buf[32] = {};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    if (n > 0) return fmt::format("modmd process {}", std::strtoll(buf, nullptr, 10));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return "another process";
}

std::string cannot_create(const fs::path& file, const fs::path& lock, int error) {
  const fs::path dir = lock.has_parent_path() ? lock.parent_path() : fs::path(".");
  std::string why;
  if (error == EACCES || error == EPERM || error == EROFS) why = fmt::format(" (the directory {} is not writable)", dir.string());
  if (error == ENOENT) why = fmt::format(" (the directory {} does not exist)", dir.string());
  std::error_code ec;
  if (error == EACCES && fs::exists(lock, ec)) why = " (the lock file exists and is not writable: another user's run?)";
  return fmt::format("{}: cannot create the lock file {}: {}{}", file.string(), lock.string(), std::strerror(error), why);
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (a.lexically_normal() == b.lexically_normal()) return true;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

// The output (existing, not `output`) that the checkpoint file says it belongs to, or "".
std::string other_output_of(const fs::path& checkpoint, const fs::path& output) {
  CheckpointIdentity id;
  try {
    id = read_checkpoint_identity(checkpoint);
  } catch (const RunError&) {
    return "";  // not a readable checkpoint: nobody's
  }
  if (id.output_file.empty() || same_file(id.output_file, output) || !fs::exists(id.output_file)) return "";
  return id.output_file;
}

}  // namespace

fs::path FileLock::lock_path(const fs::path& file) { return file.string() + ".lock"; }

// (by the lock file's absolute path)
std::map<std::string, std::weak_ptr<FileLock::Held>>& FileLock::held_locks() {
  static std::map<std::string, std::weak_ptr<Held>> m;
  return m;
}

FileLock::FileLock(const fs::path& file) {
  const fs::path lock = lock_path(file);
  const std::string key = fs::absolute(lock).lexically_normal().string();
  auto& held = held_locks();
  if (auto it = held.find(key); it != held.end() && (held_ = it->second.lock())) return;
  for (;;) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw Refusal(cannot_create(file, lock, errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = error == EWOULDBLOCK ? holder_of(fd) : "";
      ::close(fd);
      if (error == EWOULDBLOCK)
        throw Refusal(fmt::format("{}: in use by {} (it holds {}); wait until that run ends, or stop it first",
                                  file.string(), holder, lock.string()));
      throw Refusal(fmt::format("{}: cannot lock {}: {}", file.string(), lock.string(), std::strerror(error)));
    }
    struct stat opened {}, named {};
    if (::fstat(fd, &opened) != 0 || ::stat(lock.c_str(), &named) != 0 || opened.st_ino != named.st_ino ||
        opened.st_dev != named.st_dev) {
      ::close(fd);  // its holder removed it between our open and our lock: take the new one
      continue;
    }
    const std::string pid = fmt::format("{}\n", ::getpid());
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      const int error = errno;
      ::unlink(lock.c_str());
      ::close(fd);
      throw Refusal(fmt::format("{}: cannot write the lock file {}: {}", file.string(), lock.string(),
                                std::strerror(error)));
    }
    held_.reset(new Held{lock.string(), fd});
    held[key] = held_;
    return;
  }
}

std::vector<FileLock> lock_run_files(const SceneSettings& s) {
  std::vector<FileLock> locks;
  for (const auto& file : {s.output_file, s.checkpoint_file})
    if (!file.empty()) locks.emplace_back(file);
  return locks;
}

void check_new_run_files(const SceneSettings& s, bool overwrite) {
  const std::string& out = s.output_file;
  if (!out.empty() && !overwrite && fs::exists(out))
    throw Refusal(fmt::format("{}: the output file exists; pass --overwrite to replace it, --continue {} to go on "
                              "with it from its last checkpoint, or choose another with -o",
                              out, out));
  const std::string& ck = s.checkpoint_file;
  if (ck.empty() || !fs::exists(ck)) return;
  const std::string other = other_output_of(ck, out);
  if (!other.empty())
    throw Refusal(fmt::format("{}: this checkpoint belongs to the output {} of another run; a new run into {} would "
                              "replace it: name another checkpoint file with --set output.checkpoint=NAME",
                              ck, other, out.empty() ? std::string("no output") : out));
  if (!overwrite)
    throw Refusal(fmt::format("{}: the checkpoint file exists (left by an earlier run); a new run would replace it: "
                              "pass --overwrite to replace it, or go on from it with --restart {}",
                              ck, ck));
}

void check_checkpoint_belongs(const CheckpointData& c, const fs::path& checkpoint, const fs::path& output) {
  if (c.legacy)
    throw Refusal(fmt::format("{}: a checkpoint of an older modmd (format version 1, without a run id and "
                              "checksums) cannot show that it belongs to {}, so it is not appended to it; go on "
                              "from it into a new output with --restart {} -o NEW.h5",
                              checkpoint.string(), output.string(), checkpoint.string()));
  H5mdWriter::Identity o;
  try {
    o = H5mdWriter::identity(output);
  } catch (const RunError& e) {
    throw Refusal(e.what());
  }
  if (o.run_id == c.run_id) return;
  throw Refusal(fmt::format(
      "{}: belongs to another run than the output {}: the checkpoint is of run {} ({} particles, {}D, step {}), the "
      "output of run {}{}; their scenes {}. A checkpoint copied here or left behind by another run cannot continue "
      "this output: continue the output of its own run, start {} again with --overwrite, or go on from the "
      "checkpoint into a new file with --restart {} -o NEW.h5",
      checkpoint.string(), output.string(), c.run_id, c.n, c.dimension, c.step,
      o.run_id.empty() ? std::string("(none: written by an older modmd)") : o.run_id,
      o.particles ? fmt::format(" ({} particles)", o.particles) : std::string(),
      scene_hash(o.scene) == scene_hash(c.scene) ? "are the same" : "differ", output.string(),
      checkpoint.string()));
}

bool records_output(const CheckpointData& c, const fs::path& output) {
  return !output.empty() && !c.output_file.empty() && same_file(c.output_file, output);
}

std::string new_run_id() {
  std::random_device rd;
  std::string id;
  for (int k = 0; k < 4; ++k) id += fmt::format("{:08x}", static_cast<std::uint32_t>(rd()));
  return id;
}

}  // namespace modmd
