#pragma once
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <optional>
#include <vector>

#include "modmd/units.hpp"

namespace modmd {

// Writer of the H5MD 1.1 layout (de Buyl, Colberg, Hoefling 2014):
//   /h5md {version; creator; author}
//   /particles/all/{position,velocity,image,id,radius}/{step,time,value}, box {dimension,boundary,edges}
//     (edges: the D x D matrix of edge vectors, diagonal; time-dependent {step,time,value} when a
//     trajectory is written, a fixed dataset otherwise)
//   /observables/<name>/{step,time,value}
//   /parameters/scene   the resolved scene (TOML text); attribute run_id (the run that writes it)
// With physical units ([output] units) the trajectory's positions, radii and box are in nm, its
// times in ps and velocities in nm/ps, each with its H5MD `unit` attribute, and /parameters has
// the attributes units, sigma_nm, epsilon_kJ_per_mol, mass_u and tau_ps; observables stay in
// reduced units. Without, nothing carries a physical unit.
// The root attribute `complete` is 0 while the run goes on and set to 1 only after the last
// step; a crashed or failed run leaves 0.
class H5mdWriter {
 public:
  // `<file>.journal`: non-empty only while a flush is applied, or after a process was killed
  // then (the file may be half-updated until `--continue` applies it; docs/reliability.md).
  static std::filesystem::path journal_of(const std::filesystem::path& file);

  // Whose output a file is: its run id ("" when it has none), its resolved scene and the
  // particles of its frames (0 without a trajectory). Applies a journal a stopped run left
  // first (journal::recover), so call it with the file's lock held (modmd/run_files.hpp).
  // Throws RunError naming the file and the reason when it cannot be read.
  struct Identity {
    std::string run_id;
    std::string scene;
    std::uint64_t particles = 0;
  };
  static Identity identity(const std::filesystem::path& file);

  struct Frame {
    std::uint64_t step;
    double time;
    std::size_t n;
    const double* position;           // n x D, in id order
    const double* velocity = nullptr;  // optional
    const std::int32_t* image = nullptr;
    const std::int64_t* id = nullptr;
    const double* radius = nullptr;
    const double* box_edges = nullptr;  // D
    std::vector<std::pair<std::string, const double*>> fields = {};  // more per-particle fields (n values)
  };

  // A new file. `run_id` (modmd::new_run_id) goes into /parameters: the checkpoints of the run
  // carry it too, so that a restart can tell whether a checkpoint belongs to this output.
  H5mdWriter(const std::filesystem::path& file, int dimension, const std::string& author,
             const std::string& scene_toml, const std::vector<bool>& periodic, bool time_dependent_box,
             const std::vector<double>& box_edges, const std::string& run_id = "",
             const std::optional<PhysicalUnits>& units = std::nullopt);
  // Continues an existing output file (a restart): every time series is cut back to the rows
  // given (the rows it had at the checkpoint), series and summaries not in `rows` are removed,
  // and `complete` is set to 0 until the continued run ends. `units` are the run's (as when the
  // file was created).
  H5mdWriter(const std::filesystem::path& file, int dimension, const std::map<std::string, std::uint64_t>& rows,
             const std::optional<PhysicalUnits>& units = std::nullopt);
  ~H5mdWriter();
  // The rows of every time series written so far (for checkpoints).
  std::map<std::string, std::uint64_t> rows() const;
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  void write_frame(const Frame& f);
  void scalar(const std::string& name, std::uint64_t step, double time, double value, const std::string& unit);
  void vector(const std::string& name, std::uint64_t step, double time, std::span<const double> v,
              const std::string& unit);
  // /observables/<name>/mean and /error: scalar datasets (the block average of the series).
  void summary(const std::string& name, double mean, double error, std::uint64_t block, const std::string& unit);
  // Everything written so far onto the disk, atomically (a process killed during the flush
  // leaves the previous flush's file); durable: also fsynced (the flushes with a checkpoint).
  void flush(bool durable = false);
  void mark_complete();
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Series;
  enum class Quantity { length, time, velocity };
  Series& series(const std::string& group_path, int value_rank, const std::vector<std::uint64_t>& shape,
                 std::int64_t type, const std::string& unit, const std::string& time_unit = "");
  std::unique_ptr<Series> reopen_series(const std::string& path, std::uint64_t rows);
  double length_scale() const;
  std::string unit_text(Quantity q) const;
  std::filesystem::path path_;
  int dim_;
  std::optional<PhysicalUnits> units_;
  std::int64_t file_ = -1;
  std::map<std::string, std::unique_ptr<Series>> series_;
};

}  // namespace modmd
