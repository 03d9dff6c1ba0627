#pragma once
// The files of a run (docs/reliability.md): one writer per output and checkpoint, and which
// run a checkpoint belongs to.
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "modmd/checkpoint.hpp"
#include "modmd/scene.hpp"

namespace modmd {

// Exclusive use of a file by one process: an flock on `<file>.lock`, which holds the holder's
// pid, taken before the file is read for writing or written, and released (the lock file
// removed) when the last FileLock of the file in this process goes. Within one process the
// locks of one file are shared (a tool and the pipeline may both hold it).
class FileLock {
 public:
  // Throws Refusal naming the holder's pid when another process holds the lock, or with the
  // system's reason when the lock file cannot be created (a directory that does not exist or
  // is not writable).
  explicit FileLock(const std::filesystem::path& file);
  static std::filesystem::path lock_path(const std::filesystem::path& file);

 private:
  struct Held;
  static std::map<std::string, std::weak_ptr<Held>>& held_locks();  // this process's, by lock file
  std::shared_ptr<Held> held_;
};

// The locks of a run: its output file and its checkpoint file (those that are named).
std::vector<FileLock> lock_run_files(const SceneSettings& s);

// A new run into s.output_file (with its files locked): refuses (Refusal) to replace an existing
// output or checkpoint file without `overwrite`, and to replace a checkpoint file that belongs
// to another run's output even with it.
void check_new_run_files(const SceneSettings& s, bool overwrite);

// A checkpoint that would continue `output` (append to it): refuses (Refusal) one that belongs
// to another run (another run id), or that cannot show that it belongs (format version 1), with
// a message naming both sides.
void check_checkpoint_belongs(const CheckpointData& c, const std::filesystem::path& checkpoint,
                              const std::filesystem::path& output);

// Whether the checkpoint records `output` as its output (the same file, or the same path):
// a restart from it then appends to that output.
bool records_output(const CheckpointData& c, const std::filesystem::path& output);

// A new run's id: 128 random bits from the system, as 32 hex digits.
std::string new_run_id();

}  // namespace modmd
