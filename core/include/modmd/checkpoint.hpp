#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "modmd/state.hpp"

namespace modmd {

// Everything a run needs to go on bit-identically (docs/reliability.md). Written by the
// pipeline at checkpoint steps, on signals and at the end of a run; read by `--restart`.
struct CheckpointData {
  int dimension = 3;
  std::uint64_t step = 0;
  double time = 0;
  std::string scene;  // the resolved scene of the run that wrote it
  bool exact = true;  // false: written after a failure (components' state as the failure left it)
  // The run it belongs to: the id its output carries (modmd::new_run_id). A checkpoint of
  // format version 1 (legacy) has none, and no checksums.
  std::string run_id;
  bool legacy = false;

  // particles, index order as in memory (ids included)
  std::size_t n = 0;
  std::vector<double> x, v, f, inv_mass;  // n * D (inv_mass: n)
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> image;  // n * D, empty without image counters
  std::map<std::string, std::pair<int, std::vector<double>>> fields;  // name -> (components, data)
  std::int64_t next_id = 0;
  std::uint64_t generation = 0;
  std::vector<double> box_lengths;
  std::vector<std::int64_t> box_periodic;

  // pipeline
  std::uint64_t evaluations = 0, builds = 0, final_step = 0;
  double potential_energy = 0, virial = 0;
  double guard_energy = std::numeric_limits<double>::quiet_NaN();  // the divergence guard's reference (NaN: none yet)
  std::map<std::string, std::pair<std::vector<double>, std::string>> series;  // scalar series, unit
  std::string output_file;
  std::map<std::string, std::uint64_t> output_lengths;  // rows of each time series group at this step

  struct Component {
    std::string plugin;
    std::array<std::uint64_t, 4> rng{};
    StateArchive state;
  };
  std::map<std::string, Component> components;  // by scene position: "force[0]", "[integrator]"
};

// What a checkpoint says about the run it belongs to, read from its attributes alone (cheap;
// not checked against the checksums: for messages and for deciding whose file it is).
struct CheckpointIdentity {
  std::string run_id;  // "" in a version-1 checkpoint
  std::string scene_hash;
  std::string output_file;
  std::uint64_t n = 0;
  int dimension = 0;
  std::uint64_t step = 0;
};
CheckpointIdentity read_checkpoint_identity(const std::filesystem::path& file);

// The hash a checkpoint records of the resolved scene (16 hex digits).
std::string scene_hash(const std::string& resolved_toml);

// The previous checkpoint of `file`: run.ckpt.h5 -> run.ckpt.prev.h5.
std::filesystem::path previous_checkpoint(const std::filesystem::path& file);

// Writes atomically: into file + ".tmp", fsync, then the old file becomes previous_checkpoint()
// and the new one takes its name. On failure (disk full, permissions) throws RunError naming
// the path; the checkpoints already on disk are untouched.
void write_checkpoint(const std::filesystem::path& file, const CheckpointData& c);
// Throws RunError naming the file and what is missing, malformed or damaged (a part whose
// contents do not match the checksum written with it).
CheckpointData read_checkpoint(const std::filesystem::path& file);

}  // namespace modmd
