// Reading H5MD files (modmd/h5md_reader.hpp).
#include "modmd/h5md_reader.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <hdf5.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <utility>

#include "journal_vfd.hpp"
#include "modmd/error.hpp"
#include "modmd/input_file.hpp"

namespace modmd {
namespace {
namespace fs = std::filesystem;
using Cause = H5mdReadError::Cause;

// Owns an HDF5 identifier.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid(hid_t id, Closer c) : id_(id), close_(c) {}
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

// Silences HDF5's error printing while it lives (errors become exceptions with the file name).
class Quiet {
 public:
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

std::string shape_text(const std::vector<std::uint64_t>& d) { return fmt::format("[{}]", fmt::join(d, ", ")); }

const char* axis(std::size_t k) { return k == 0 ? "x" : k == 1 ? "y" : "z"; }

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integers";
    case H5T_FLOAT: return "floating-point numbers";
    case H5T_STRING: return "strings";
    default: return "data that is neither integer nor floating-point";
  }
}

[[noreturn]] void cannot_open(const std::string& file, const std::string& why) {
  throw H5mdReadError(Cause::file, cannot_open_message(file, why));
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n\v\f");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r\n\v\f") - b + 1);
}

}  // namespace

bool h5md_complete(const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return false;
  const fs::path journal = journal::journal_path(file);
  if (fs::exists(journal, ec) && fs::file_size(journal, ec) > 0) return false;
  Quiet quiet;
  const Hid f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok() || H5Aexists(f.get(), "complete") <= 0) return false;
  const Hid at(H5Aopen(f.get(), "complete", H5P_DEFAULT), H5Aclose);
  int complete = 0;
  if (!at.ok() || H5Aread(at.get(), H5T_NATIVE_INT, &complete) < 0) return false;
  return complete == 1;
}

std::vector<std::uint64_t> H5mdFile::Element::record() const {
  return series ? std::vector<std::uint64_t>(dims.begin() + 1, dims.end()) : dims;
}
std::uint64_t H5mdFile::Element::records() const { return series ? dims[0] : 1; }

H5mdFile::H5mdFile(std::string file) : file_(std::move(file)) {
  if (const std::string why = input_file_problem(file_); !why.empty()) cannot_open(file_, why);
  Quiet quiet;
  errno = 0;
  const htri_t is = H5Fis_hdf5(file_.c_str());
  if (is < 0) cannot_open(file_, std::strerror(errno ? errno : EIO));
  if (is == 0) fail("not an HDF5 file (H5MD files are HDF5; for extended XYZ set format = \"extxyz\")");
  id_ = H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (id_ < 0) fail("HDF5 cannot open the file (is another program writing it?)");
}

H5mdFile::~H5mdFile() {
  if (id_ >= 0) H5Fclose(id_);
}

void H5mdFile::fail(const std::string& message) const {
  throw H5mdReadError(Cause::file, fmt::format("{}: {}", file_, message));
}

bool H5mdFile::has(const std::string& path) const {
  Quiet quiet;
  std::size_t b = path.starts_with('/') ? 1 : 0;
  for (;;) {
    const std::size_t e = path.find('/', b);
    const std::string part = path.substr(0, e);
    if (H5Lexists(id_, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (e == std::string::npos) return true;
    b = e + 1;
  }
}

std::vector<std::string> H5mdFile::members(const std::string& group) const {
  std::vector<std::string> names;
  if (!has(group)) return names;
  Quiet quiet;
  const Hid g(H5Gopen2(id_, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) fail(fmt::format("{} is not a group", group));
  auto add = [](hid_t, const char* name, const H5L_info_t*, void* out) -> herr_t {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  };
  if (H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, nullptr, add, &names) < 0)
    fail(fmt::format("cannot list the members of {}", group));
  return names;
}

namespace {
void expect_type(const H5mdFile& f, hid_t dataset, H5T_class_t want, const std::string& path) {
  const Hid t(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t got = t.ok() ? H5Tget_class(t.get()) : H5T_NO_CLASS;
  if (got != want) f.fail(fmt::format("{} holds {}; expected {}", path, class_name(got), class_name(want)));
}

// The value dataset of element `path`: `value` of a group (a time series), or the dataset itself.
hid_t open_value(const H5mdFile& f, hid_t file, const std::string& path, bool& series) {
  const Hid obj(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.ok()) f.fail(fmt::format("cannot open {}", path));
  const H5I_type_t type = H5Iget_type(obj.get());
  series = type == H5I_GROUP;
  if (type == H5I_DATASET) return H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (type != H5I_GROUP) f.fail(fmt::format("{} is neither a dataset nor a group", path));
  if (!f.has(path + "/value")) f.fail(fmt::format("{} is a group without a 'value' dataset", path));
  return H5Dopen2(obj.get(), "value", H5P_DEFAULT);
}

std::string value_path(const std::string& path, bool series) { return series ? path + "/value" : path; }
std::string element_path(const H5mdFile::Element& e) {
  return e.series ? e.path.substr(0, e.path.size() - std::strlen("/value")) : e.path;
}
}  // namespace

std::optional<H5mdFile::Element> H5mdFile::element(const std::string& path, Data data) const {
  if (!has(path)) return std::nullopt;
  Quiet quiet;
  Element e;
  const Hid value(open_value(*this, id_, path, e.series), H5Dclose);
  e.path = value_path(path, e.series);
  if (!value.ok()) fail(fmt::format("cannot open {}", e.path));
  if (e.series && has(path + "/step")) {
    const std::string spath = path + "/step";
    const Hid step(H5Dopen2(id_, spath.c_str(), H5P_DEFAULT), H5Dclose);
    if (!step.ok()) fail(fmt::format("cannot open {} (a dataset of integers)", spath));
    expect_type(*this, step.get(), H5T_INTEGER, spath);
  }
  expect_type(*this, value.get(), data == Data::floating ? H5T_FLOAT : H5T_INTEGER, e.path);
  const Hid sp(H5Dget_space(value.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  if (rank < 0 || (e.series && rank < 1)) fail(fmt::format("cannot read the shape of {}", e.path));
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(sp.get(), dims.data(), nullptr);
  e.dims.assign(dims.begin(), dims.end());
  return e;
}

std::vector<std::int64_t> H5mdFile::steps(const Element& e) const {
  std::vector<std::int64_t> s;
  if (!e.series) return s;
  const std::string path = element_path(e), spath = path + "/step";
  if (!has(spath)) return s;
  Quiet quiet;
  const Hid step(H5Dopen2(id_, spath.c_str(), H5P_DEFAULT), H5Dclose);
  if (!step.ok()) fail(fmt::format("cannot open {} (a dataset of integers)", spath));
  expect_type(*this, step.get(), H5T_INTEGER, spath);
  const Hid sp(H5Dget_space(step.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.get());
  const std::uint64_t nf = e.records();
  if (rank == 1) {
    hsize_t len = 0;
    H5Sget_simple_extent_dims(sp.get(), &len, nullptr);
    if (len != nf)
      fail(fmt::format("{} has {} entries but {} has {} frames; a time series has one step per frame", spath, len,
                       e.path, nf));
    s.resize(static_cast<std::size_t>(len));
    if (len > 0 && H5Dread(step.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()) < 0)
      fail(fmt::format("cannot read the steps of {}", e.path));
  } else if (rank == 0) {
    std::int64_t every = 0, offset = 0;
    if (H5Dread(step.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &every) < 0)
      fail(fmt::format("cannot read the step of {}", e.path));
    if (H5Aexists(step.get(), "offset") > 0) {
      const Hid a(H5Aopen(step.get(), "offset", H5P_DEFAULT), H5Aclose);
      const Hid asp(H5Aget_space(a.get()), H5Sclose);
      const Hid at(H5Aget_type(a.get()), H5Tclose);
      if (H5Sget_simple_extent_npoints(asp.get()) != 1 || H5Tget_class(at.get()) != H5T_INTEGER ||
          H5Aread(a.get(), H5T_NATIVE_INT64, &offset) < 0)
        fail(fmt::format("cannot read the offset attribute of the step of {} (expected one integer)", e.path));
    }
    for (std::uint64_t i = 0; i < nf; ++i) {
      std::int64_t st = 0;
      if (__builtin_mul_overflow(static_cast<std::int64_t>(i), every, &st) || __builtin_add_overflow(st, offset, &st))
        fail(fmt::format("the steps of {} (offset {} + i * {}) overflow", e.path, offset, every));
      s.push_back(st);
    }
  } else {
    fail(fmt::format("{} has rank {}; expected a scalar (the step interval) or one entry per frame", spath, rank));
  }
  return s;
}

namespace {
// Reads record `index` of e (all of it when time-independent) as `memtype` into buf.
void read_record(const H5mdFile& f, hid_t file, const H5mdFile::Element& e, std::uint64_t index, hid_t memtype,
                 void* buf) {
  std::uint64_t count_all = 1;
  for (std::uint64_t d : e.record()) count_all *= d;
  if (count_all == 0) return;
  Quiet quiet;
  const Hid value(H5Dopen2(file, e.path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!value.ok()) f.fail(fmt::format("cannot open {}", e.path));
  herr_t r;
  if (!e.series) {
    r = H5Dread(value.get(), memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
  } else {
    if (index >= e.records())
      f.fail(fmt::format("{} has {} records; record {} was asked for", e.path, e.records(), index));
    const Hid fsp(H5Dget_space(value.get()), H5Sclose);
    std::vector<hsize_t> start(e.dims.size(), 0), count(e.dims.begin(), e.dims.end());
    start[0] = index;
    count[0] = 1;
    H5Sselect_hyperslab(fsp.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    const Hid msp(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
    r = H5Dread(value.get(), memtype, msp.get(), fsp.get(), H5P_DEFAULT, buf);
  }
  if (r < 0) f.fail(fmt::format("cannot read record {} of {} (wrong data type?)", index, e.path));
}

std::size_t record_size(const H5mdFile::Element& e) {
  std::size_t n = 1;
  for (std::uint64_t d : e.record()) n *= static_cast<std::size_t>(d);
  return n;
}
}  // namespace

std::vector<double> H5mdFile::doubles(const Element& e, std::uint64_t index) const {
  std::vector<double> out(record_size(e));
  read_record(*this, id_, e, index, H5T_NATIVE_DOUBLE, out.data());
  return out;
}
std::vector<std::int64_t> H5mdFile::int64s(const Element& e, std::uint64_t index) const {
  std::vector<std::int64_t> out(record_size(e));
  read_record(*this, id_, e, index, H5T_NATIVE_INT64, out.data());
  return out;
}
std::vector<std::int32_t> H5mdFile::int32s(const Element& e, std::uint64_t index) const {
  std::vector<std::int32_t> out(record_size(e));
  read_record(*this, id_, e, index, H5T_NATIVE_INT32, out.data());
  return out;
}

std::optional<std::vector<double>> H5mdFile::scalar_series(const std::string& name) const {
  const std::string path = "/observables/" + name;
  const auto e = element(path, Data::floating);
  if (!e) return std::nullopt;
  if (!e->series || e->dims.size() != 1)
    fail(fmt::format("{} has shape {}; expected a time series of scalars, [samples]", e->path, shape_text(e->dims)));
  std::vector<double> out(static_cast<std::size_t>(e->dims[0]));
  if (out.empty()) return out;
  Quiet quiet;
  const Hid value(H5Dopen2(id_, e->path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!value.ok() || H5Dread(value.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(fmt::format("cannot read {}", e->path));
  return out;
}

namespace {
// /particles/<group>/box, opened; the path is `box`.
hid_t open_box(const H5mdFile& f, hid_t file, const std::string& particle_group, std::string& box) {
  box = "/particles/" + particle_group + "/box";
  if (!f.has("/particles/" + particle_group))
    f.fail(fmt::format("has no /particles/{} group (not an H5MD file written by modmd?)", particle_group));
  if (!f.has(box)) f.fail(fmt::format("has no {} group (not an H5MD file written by modmd?)", box));
  const hid_t g = H5Gopen2(file, box.c_str(), H5P_DEFAULT);
  if (g < 0) f.fail(fmt::format("{} is not a group", box));
  return g;
}
}  // namespace

int H5mdFile::box_dimension(const std::string& particle_group) const {
  Quiet quiet;
  std::string box;
  const Hid g(open_box(*this, id_, particle_group, box), H5Gclose);
  if (H5Aexists(g.get(), "dimension") <= 0) fail(fmt::format("{} has no 'dimension' attribute (not an H5MD file?)", box));
  const Hid a(H5Aopen(g.get(), "dimension", H5P_DEFAULT), H5Aclose);
  const Hid sp(H5Aget_space(a.get()), H5Sclose);
  int d = 0;
  if (H5Sget_simple_extent_npoints(sp.get()) != 1 || H5Aread(a.get(), H5T_NATIVE_INT, &d) < 0)
    fail(fmt::format("cannot read the attribute {}/dimension (expected one integer)", box));
  return d;
}

std::vector<bool> H5mdFile::box_boundary(const std::string& particle_group, int dimension) const {
  Quiet quiet;
  std::string box;
  const Hid g(open_box(*this, id_, particle_group, box), H5Gclose);
  const std::string where = box + " boundary";
  if (H5Aexists(g.get(), "boundary") <= 0) fail(fmt::format("{} has no 'boundary' attribute", box));
  const Hid a(H5Aopen(g.get(), "boundary", H5P_DEFAULT), H5Aclose);
  const Hid ft(H5Aget_type(a.get()), H5Tclose);
  const Hid sp(H5Aget_space(a.get()), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
  if (H5Tget_class(ft.get()) != H5T_STRING || n != dimension)
    fail(fmt::format("{} must be {} strings (\"periodic\" or \"none\")", where, dimension));
  std::vector<std::string> s;
  if (H5Tis_variable_str(ft.get()) > 0) {
    const Hid mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.get(), H5T_VARIABLE);
    std::vector<char*> buf(static_cast<std::size_t>(n), nullptr);
    if (H5Aread(a.get(), mt.get(), buf.data()) < 0) fail(fmt::format("cannot read {}", where));
    for (char* p : buf) {
      s.emplace_back(p ? p : "");
      H5free_memory(p);
    }
  } else {
    const std::size_t size = H5Tget_size(ft.get());
    std::vector<char> buf(size * static_cast<std::size_t>(n) + 1, '\0');
    if (H5Aread(a.get(), ft.get(), buf.data()) < 0) fail(fmt::format("cannot read {}", where));
    for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
      std::string v(&buf[k * size], size);
      s.push_back(trim(v.substr(0, v.find('\0'))));
    }
  }
  std::vector<bool> per;
  for (const auto& b : s) {
    if (b == "periodic") per.push_back(true);
    else if (b == "none") per.push_back(false);
    else fail(fmt::format("{}: expected \"periodic\" or \"none\", found \"{}\"", where, shown(b)));
  }
  return per;
}

// ---- one frame of a particle group ------------------------------------------------------------

int H5mdFrameReader::dimension_of(const std::string& file, const std::string& group) {
  return H5mdFile(file).box_dimension(group);
}

H5mdFrameReader::H5mdFrameReader(std::string file, int dim, std::int64_t frame, std::string group)
    : file_(std::move(file)), group_(std::move(group)), dim_(dim) {
  const H5mdFile f(file_);
  const int d = f.box_dimension(group_);
  if (d != dim_)
    f.fail(fmt::format("the file is {}-dimensional (/particles/{}/box dimension = {}) but the scene is "
                       "{}-dimensional ([system] dimension = {})",
                       d, group_, d, dim_, dim_));
  periodic_ = f.box_boundary(group_, dim_);
  const std::string prefix = "/particles/" + group_ + "/";
  const auto pos = f.element(prefix + "position", H5mdFile::Data::floating);
  if (!pos) f.fail(fmt::format("has no {}position (no positions to read)", prefix));
  position_path_ = prefix + "position";
  const auto rec = pos->record();
  if (rec.size() != 2 || rec[1] != static_cast<std::uint64_t>(dim_))
    f.fail(fmt::format("{} has records of shape {}; expected [N, {}]", pos->path, shape_text(rec), dim_));
  n_ = static_cast<std::size_t>(rec[0]);
  const auto nf = static_cast<std::int64_t>(pos->records());
  if (nf == 0) f.fail(fmt::format("{} has no frames (was the run stopped before the first one?)", pos->path));
  if (frame < -nf || frame >= nf)
    throw H5mdReadError(Cause::frame,
                        fmt::format("frame {} does not exist: '{}' has {} position frame{} (0 ... {}, or "
                                    "-{} ... -1 counting from the end)",
                                    frame, file_, nf, nf == 1 ? "" : "s", nf - 1, nf));
  frame_ = static_cast<std::uint64_t>(frame < 0 ? nf + frame : frame);
  const auto steps = f.steps(*pos);
  if (!steps.empty()) step_ = steps[frame_];
  has_radius_ = f.has(prefix + "radius");
}

namespace {
// The record of e that belongs to the position frame `frame` at `step`: the one with the same
// step, or the same index when the steps are not known.
std::uint64_t index_for(const H5mdFile& f, const H5mdFile::Element& e, std::uint64_t frame,
                        std::optional<std::int64_t> step) {
  if (!e.series) return 0;
  const auto steps = f.steps(e);
  if (step && !steps.empty()) {
    const auto it = std::find(steps.begin(), steps.end(), *step);
    if (it == steps.end())
      throw H5mdReadError(Cause::frame, fmt::format("{}: {} has no record at step {} (the step of position frame {}); "
                                                    "choose a frame where both were written",
                                                    f.name(), e.path, *step, frame));
    return static_cast<std::uint64_t>(it - steps.begin());
  }
  if (frame >= e.records())
    throw H5mdReadError(Cause::frame, fmt::format("{}: {} has only {} records, fewer than the positions", f.name(),
                                                  e.path, e.records()));
  return frame;
}

void expect_record(const H5mdFile& f, const H5mdFile::Element& e, const std::vector<std::uint64_t>& want,
                   std::size_t n) {
  const auto rec = e.record();
  if (rec != want)
    f.fail(fmt::format("{} has records of shape {}; expected {} (N = {} particles, as in the positions)", e.path,
                       shape_text(rec), shape_text(want), n));
}

// Box lengths from an edges record: D lengths, or a diagonal D x D matrix.
std::vector<double> box_lengths(const H5mdFile& f, const H5mdFile::Element& edges, const std::vector<double>& e,
                                std::size_t d) {
  const bool mat = e.size() == d * d && d > 1;
  std::vector<double> L(d);
  for (std::size_t r = 0; r < d; ++r) {
    if (mat)
      for (std::size_t k = 0; k < d; ++k)
        if (k != r && e[r * d + k] != 0.0)
          f.fail(fmt::format("the box is not orthorhombic ({} has the off-diagonal entry {} = {}); modmd boxes "
                             "are orthorhombic",
                             edges.path, shape_text({r, k}), e[r * d + k]));
    L[r] = mat ? e[r * d + r] : e[r];
    if (!(L[r] > 0) || !std::isfinite(L[r]))
      f.fail(fmt::format("{}: the box length along {} must be positive, found {}", edges.path, axis(r), L[r]));
  }
  return L;
}
}  // namespace

ParticleFrame H5mdFrameReader::read() const {
  const H5mdFile f(file_);
  using Data = H5mdFile::Data;
  const std::string prefix = "/particles/" + group_ + "/";
  ParticleFrame out;
  out.n = n_;
  const auto n = static_cast<std::uint64_t>(n_), d = static_cast<std::uint64_t>(dim_);
  auto record_of = [&](const H5mdFile::Element& e) { return index_for(f, e, frame_, step_); };

  const auto pos = f.element(prefix + "position", Data::floating);
  if (!pos) f.fail(fmt::format("has no {}position", prefix));
  expect_record(f, *pos, {n, d}, n_);
  out.x = f.doubles(*pos, frame_);
  for (double x : out.x)
    if (!std::isfinite(x)) f.fail(fmt::format("{} holds non-finite positions in frame {}", pos->path, frame_));

  if (const auto vel = f.element(prefix + "velocity", Data::floating)) {
    expect_record(f, *vel, {n, d}, n_);
    out.v = f.doubles(*vel, record_of(*vel));
    for (double v : out.v)
      if (!std::isfinite(v)) f.fail(fmt::format("{} holds non-finite velocities", vel->path));
  }
  if (has_radius_) {
    const auto rad = f.element(prefix + "radius", Data::floating);
    if (!rad) f.fail(fmt::format("{}radius disappeared (did the file change while modmd was reading it?)", prefix));
    expect_record(f, *rad, {n}, n_);
    out.radius = f.doubles(*rad, record_of(*rad));
    for (double r : out.radius)
      if (!std::isfinite(r) || r < 0)
        f.fail(fmt::format("{} holds a radius {} (radii must be finite and >= 0)", rad->path, r));
  }
  if (const auto id = f.element(prefix + "id", Data::integer)) {
    expect_record(f, *id, {n}, n_);
    out.id = f.int64s(*id, record_of(*id));
  }
  if (const auto img = f.element(prefix + "image", Data::integer)) {
    expect_record(f, *img, {n, d}, n_);
    out.image = f.int32s(*img, record_of(*img));
  }
  if (const auto edges = f.element(prefix + "box/edges", Data::floating)) {
    const auto rec = edges->record();
    const bool vec = rec.size() == 1 && rec[0] == d;
    const bool mat = rec.size() == 2 && rec[0] == d && rec[1] == d;
    if (!vec && !mat)
      f.fail(fmt::format("{} has records of shape {}; expected [{}] (or [{}, {}])", edges->path, shape_text(rec), dim_,
                         dim_, dim_));
    out.edges = box_lengths(f, *edges, f.doubles(*edges, record_of(*edges)), static_cast<std::size_t>(d));
  }
  out.periodic = periodic_;
  return out;
}

}  // namespace modmd
