#pragma once
// Reading H5MD files (the layout H5mdWriter writes, modmd/h5md.hpp): particle groups' elements
// (position, velocity, image, id, radius, box edges, more per-particle fields) and observables'
// time series. Every element may be time-dependent (a group with step, time, value) or
// time-independent (a plain dataset). Every problem is an H5mdReadError naming the file, the
// dataset and what was expected; the data type class (floating point or integer) of each
// dataset is checked, since HDF5 would convert integer positions or truncate floating-point
// steps without a word.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace modmd {

struct H5mdReadError : std::runtime_error {
  // What is at fault: the file (missing, not HDF5, a dataset of the wrong type or shape) or the
  // frame asked for (no such frame, an element without a record at its step).
  enum class Cause { file, frame };
  Cause cause;
  H5mdReadError(Cause c, const std::string& what) : std::runtime_error(what), cause(c) {}
};

// Whether `file` is the output of a finished run: it exists, no journal is pending (a run killed
// while a flush was applied: not to be read), it opens, and its root attribute `complete` is 1.
// Never throws.
bool h5md_complete(const std::string& file);

class H5mdFile {
 public:
  enum class Data { floating, integer };

  // An element: `path` is its value dataset (for messages), `dims` the value's shape, of which
  // a time series' first entry counts the records.
  struct Element {
    std::string path;
    bool series = false;
    std::vector<std::uint64_t> dims;
    std::vector<std::uint64_t> record() const;  // the shape of one record
    std::uint64_t records() const;              // 1 for a time-independent element
  };

  // Opens `file` read-only: a regular file (input_file.hpp), HDF5.
  explicit H5mdFile(std::string file);
  ~H5mdFile();
  H5mdFile(const H5mdFile&) = delete;
  H5mdFile& operator=(const H5mdFile&) = delete;

  const std::string& name() const { return file_; }
  [[noreturn]] void fail(const std::string& message) const;  // H5mdReadError "<file>: <message>"

  // Whether the absolute path ("/particles/all/radius") exists, checked link by link.
  bool has(const std::string& path) const;
  // The members of a group ("/particles", "/observables"); empty when it does not exist.
  std::vector<std::string> members(const std::string& group) const;
  std::vector<std::string> particle_groups() const { return members("/particles"); }
  std::vector<std::string> observables() const { return members("/observables"); }

  // The element at `path` with values of class `data`; nullopt when the path does not exist.
  std::optional<Element> element(const std::string& path, Data data) const;
  // The steps of a time series: explicit (one per record) or a fixed interval (a scalar step
  // with an optional offset attribute). Empty: not known (no step dataset, or not a series).
  std::vector<std::int64_t> steps(const Element& e) const;
  // Record `index` of e (all of a time-independent element), converted to the type asked for.
  std::vector<double> doubles(const Element& e, std::uint64_t index) const;
  std::vector<std::int64_t> int64s(const Element& e, std::uint64_t index) const;
  std::vector<std::int32_t> int32s(const Element& e, std::uint64_t index) const;

  // The time series of a scalar observable, /observables/<name>/value of shape [samples].
  // nullopt when the file has no such observable; an error when it is not a scalar series.
  std::optional<std::vector<double>> scalar_series(const std::string& name) const;

  // The box group of a particle group: its `dimension` attribute (one integer) and `boundary`
  // ("periodic" or "none" per axis, fixed- or variable-length strings).
  int box_dimension(const std::string& particle_group) const;
  std::vector<bool> box_boundary(const std::string& particle_group, int dimension) const;

 private:
  std::string file_;
  std::int64_t id_ = -1;  // the HDF5 file identifier
};

// One frame of particles as read from a file, `dim` components per particle.
struct ParticleFrame {
  std::size_t n = 0;
  std::vector<double> x, v, radius;          // v, radius empty when the file has none
  std::vector<std::int64_t> id;              // empty: no ids in the file
  std::vector<std::int32_t> image;           // empty: no image counters in the file
  std::optional<std::vector<double>> edges;  // box lengths; none: the file has no box edges
  std::vector<bool> periodic;                // per axis, from the box's boundary attribute
};

// A frame of /particles/<group>: the position record `frame` (0 the first, negative counts from
// the end) and the records of the other elements written at its step (the same index when the
// steps are not known). The constructor checks the file's structure (the box's dimension against
// `dim`, the position's shape, the frame), so that size() and has_radius() are known before
// read() reads the values; read() checks shapes, types and values (finite positions and
// velocities, finite radii >= 0, an orthorhombic box of positive lengths).
class H5mdFrameReader {
 public:
  H5mdFrameReader(std::string file, int dim, std::int64_t frame, std::string group = "all");
  // The `dimension` attribute of /particles/<group>/box, for readers that take the dimension from
  // the file.
  static int dimension_of(const std::string& file, const std::string& group = "all");

  std::size_t size() const { return n_; }
  bool has_radius() const { return has_radius_; }
  std::uint64_t frame_index() const { return frame_; }
  const std::string& position_path() const { return position_path_; }  // "/particles/<group>/position"
  ParticleFrame read() const;

 private:
  std::string file_, group_, position_path_;
  int dim_;
  std::size_t n_ = 0;
  std::uint64_t frame_ = 0;           // index of the chosen position record
  std::optional<std::int64_t> step_;  // its step, when known
  bool has_radius_ = false;
  std::vector<bool> periodic_;
};

}  // namespace modmd
