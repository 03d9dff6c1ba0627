#include "modmd/h5md.hpp"

#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "modmd/abi.hpp"
#include "modmd/error.hpp"
#include "journal_vfd.hpp"

namespace modmd {

namespace {
// No HDF5 clean-up at process exit: after a failed write (disk full) HDF5 1.10 cannot close the
// file and its exit handler then crashes. Every file modmd writes is closed explicitly; a
// failed one is left as it is (its `complete` attribute is 0).
const int kNoHdf5Atexit = (H5dont_atexit(), 0);

// File access through the journaled driver (journal_vfd.hpp: every flush is atomic), with a
// metadata cache that never evicts: metadata is written only at an explicit flush, so the
// bytes the driver holds between flushes are few.
hid_t quiet_cache_fapl() {
  hid_t fapl = journal::fapl();
  H5AC_cache_config_t mdc;
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  if (H5Pget_mdc_config(fapl, &mdc) >= 0) {
    mdc.evictions_enabled = false;
    mdc.incr_mode = H5C_incr__off;
    mdc.flash_incr_mode = H5C_flash_incr__off;
    mdc.decr_mode = H5C_decr__off;
    H5Pset_mdc_config(fapl, &mdc);
  }
  return fapl;
}

// ": <the system's reason>" when the file driver saw a failed call on `file` (a full disk, a
// file-size limit, permissions), else "".
std::string reason(const std::filesystem::path& file) {
  const std::string why = journal::failure_reason(file);
  return why.empty() ? "" : ": " + why;
}

// Why an existing file cannot be opened: the system's reason when it cannot be read at all, else
// that its contents are not a readable HDF5 file.
std::string open_failure(const std::filesystem::path& file) {
  if (::access(file.c_str(), R_OK) != 0) return std::strerror(errno);
  return "not a readable HDF5 file (damaged, e.g. by a full disk?)";
}

// A restart rewrites the output before appending to it: every object is copied into a fresh
// file, which then replaces the old one (rename). Whatever a killed process left half-updated in
// the old file's bookkeeping does not carry over; a kill during the copy leaves the old file.
void rewrite_copy(const std::filesystem::path& file) {
  const std::filesystem::path tmp = file.string() + ".restart.tmp";
  journal::recover(file);  // a flush the stopped run did not finish applying
  hid_t src = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (src < 0)
    throw RunError(fmt::format("{}: cannot open the output file to continue it: {}; go on into a new file with "
                               "--restart CHECKPOINT -o NEW.h5",
                               file.string(), open_failure(file)));
  const hid_t fapl = journal::fapl();  // (plain POSIX writes for a new file; failures keep their reason)
  hid_t dst = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  bool ok = dst >= 0;
  if (ok) {
    H5G_info_t info;
    H5Gget_info(src, &info);
    for (hsize_t k = 0; k < info.nlinks && ok; ++k) {
      char name[512];
      H5Lget_name_by_idx(src, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
      ok = H5Ocopy(src, name, dst, name, H5P_DEFAULT, H5P_DEFAULT) >= 0;
    }
    const int zero = 0;
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(dst, "complete", H5T_NATIVE_INT, s, H5P_DEFAULT, H5P_DEFAULT);
    ok = ok && a >= 0 && H5Awrite(a, H5T_NATIVE_INT, &zero) >= 0;
    if (a >= 0) H5Aclose(a);
    H5Sclose(s);
    ok = H5Fclose(dst) >= 0 && ok;
  }
  H5Fclose(src);
  std::error_code ec;
  if (ok) std::filesystem::rename(tmp, file, ec);
  if (!ok || ec) {
    const std::string why = ec ? ec.message() : journal::failure_reason(tmp);
    std::filesystem::remove(tmp, ec);
    throw RunError(fmt::format("{}: cannot copy the output file to continue it{}; go on into a new file with "
                               "--restart CHECKPOINT -o NEW.h5",
                               file.string(),
                               why.empty() ? " (its contents are damaged, e.g. by a killed run or a full disk?)"
                                           : ": " + why));
  }
}

void check(herr_t r, const std::filesystem::path& p, const char* what) {
  if (r < 0) throw RunError(fmt::format("{}: HDF5 error while {}{}", p.string(), what, reason(p)));
}
hid_t checked(hid_t id, const std::filesystem::path& p, const char* what) {
  if (id < 0) throw RunError(fmt::format("{}: HDF5 error while {}{}", p.string(), what, reason(p)));
  return id;
}
void attr_string(hid_t obj, const char* name, const std::string& value) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.size() + 1);
  H5Tset_strpad(t, H5T_STR_NULLTERM);
  H5Tset_cset(t, H5T_CSET_UTF8);
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, value.c_str());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}
// The type of variable-length UTF-8 strings (close it with H5Tclose).
hid_t text_type() {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  return t;
}
// A `unit` attribute: a variable-length string, which h5py (and so MDAnalysis' H5MD reader)
// reads as text rather than bytes.
void attr_unit(hid_t obj, const std::string& unit) {
  hid_t t = text_type();
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, "unit", t, s, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = unit.c_str();
  H5Awrite(a, t, &text);
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}
// The string attribute attr_string() wrote (fixed length), at `object` below `file`.
std::string read_attr_string(hid_t file, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(file, object, name, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  std::string out(H5Tget_size(t), '\0');
  const bool ok = a >= 0 && H5Aread(a, t, out.data()) >= 0;
  H5Tclose(t);
  H5Aclose(a);
  if (!ok) return "";
  out.resize(std::strlen(out.c_str()));
  return out;
}
// A scalar variable-length string dataset (/parameters/scene).
std::string read_text_dataset(hid_t file, const char* name) {
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  const hid_t t = text_type();
  char* p = nullptr;
  std::string out;
  if (d >= 0 && H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) >= 0 && p) out = p;
  if (p) H5free_memory(p);
  H5Tclose(t);
  H5Dclose(d);
  return out;
}
void attr_int(hid_t obj, const char* name, std::vector<int> v, bool scalar) {
  hsize_t n = v.size();
  hid_t s = scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(obj, name, H5T_NATIVE_INT, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, v.data());
  H5Aclose(a);
  H5Sclose(s);
}
// Box edges as the D x D matrix of edge vectors (diagonal for our orthorhombic boxes). H5MD
// also allows a D-vector for cuboid boxes, but the matrix form is what MDAnalysis reads.
std::vector<double> edge_matrix(const std::vector<double>& L) {
  const std::size_t d = L.size();
  std::vector<double> m(d * d, 0.0);
  for (std::size_t k = 0; k < d; ++k) m[k * d + k] = L[k];
  return m;
}
hid_t group(hid_t parent, const std::string& name) {
  if (H5Lexists(parent, name.c_str(), H5P_DEFAULT) > 0) return H5Gopen2(parent, name.c_str(), H5P_DEFAULT);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t g = H5Gcreate2(parent, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  return g;
}
// Extendable dataset: first dimension unlimited, chunked one record (or 256 scalars) at a time.
hid_t extendable(hid_t g, const char* name, hid_t type, const std::vector<hsize_t>& rec) {
  std::vector<hsize_t> dims{0}, maxd{H5S_UNLIMITED}, chunk{rec.empty() ? hsize_t(256) : hsize_t(1)};
  for (auto r : rec) {
    dims.push_back(r);
    maxd.push_back(r);
    chunk.push_back(r);
  }
  hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxd.data());
  hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(p, static_cast<int>(chunk.size()), chunk.data());
  hid_t d = H5Dcreate2(g, name, type, s, H5P_DEFAULT, p, H5P_DEFAULT);
  H5Pclose(p);
  H5Sclose(s);
  return d;
}
herr_t append(hid_t ds, hid_t type, hsize_t index, const std::vector<hsize_t>& rec, const void* data) {
  std::vector<hsize_t> dims{index + 1}, start{index}, count{1};
  for (auto r : rec) {
    dims.push_back(r);
    start.push_back(0);
    count.push_back(r);
  }
  if (H5Dset_extent(ds, dims.data()) < 0) return -1;
  hid_t fs = H5Dget_space(ds);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hid_t ms = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  const herr_t r = H5Dwrite(ds, type, ms, fs, H5P_DEFAULT, data);
  H5Sclose(ms);
  H5Sclose(fs);
  return r;
}
}  // namespace

struct H5mdWriter::Series {
  hid_t g = -1, step = -1, time = -1, value = -1, type = -1;
  bool own_type = false;  // type came from H5Dget_type (a reopened file) and must be closed
  std::vector<hsize_t> rec;
  hsize_t n = 0;
  ~Series() {
    if (own_type) H5Tclose(type);
    for (hid_t h : {step, time, value})
      if (h >= 0) H5Dclose(h);
    if (g >= 0) H5Gclose(g);
  }
  void add(std::uint64_t st, double t, const void* v, const std::filesystem::path& file) {
    const std::int64_t s64 = static_cast<std::int64_t>(st);
    if (append(step, H5T_NATIVE_INT64, n, {}, &s64) < 0 || append(time, H5T_NATIVE_DOUBLE, n, {}, &t) < 0 ||
        append(value, type, n, rec, v) < 0)
      throw RunError(fmt::format("{}: writing a time series failed{}", file.string(),
                                 reason(file).empty() ? " (disk full? file removed?)" : reason(file)));
    ++n;
  }
  void cut(hsize_t rows) {  // back to the first `rows` records
    for (hid_t ds : {step, time, value}) {
      hid_t sp = H5Dget_space(ds);
      std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
      H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
      H5Sclose(sp);
      dims[0] = rows;
      H5Dset_extent(ds, dims.data());
    }
    n = rows;
  }
};

namespace {

// ---- a new file -----------------------------------------------------------------------------

hid_t create_file(const std::filesystem::path& file) {
  hid_t fapl = quiet_cache_fapl();
  const hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (f < 0)
    throw RunError(fmt::format("{}: cannot create the output file{}", file.string(),
                               reason(file).empty() ? " (permissions? directory exists?)" : reason(file)));
  return f;
}

// /h5md: the H5MD version, the creator (modmd and its version) and the author.
void write_h5md_group(hid_t file, const std::filesystem::path& path, const std::string& author) {
  hid_t h5md = checked(group(file, "h5md"), path, "creating /h5md");
  attr_int(h5md, "version", {1, 1}, false);
  hid_t creator = group(h5md, "creator");
  attr_string(creator, "name", "modmd");
  attr_string(creator, "version", version_string());
  H5Gclose(creator);
  hid_t auth = group(h5md, "author");
  attr_string(auth, "name", author);
  H5Gclose(auth);
  H5Gclose(h5md);
}

// The box's `boundary` attribute: "periodic" or "none" per axis (fixed-length strings).
void attr_boundary(hid_t box, const std::vector<bool>& periodic) {
  const hsize_t n = periodic.size();
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 9);
  std::vector<char> buf(9 * n, '\0');
  for (hsize_t k = 0; k < n; ++k) std::snprintf(&buf[9 * k], 9, "%s", periodic[k] ? "periodic" : "none");
  hid_t s = H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(box, "boundary", t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, buf.data());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}

// The fixed box of an output without a trajectory: /particles/all/box/edges, a D x D dataset.
void write_fixed_edges(hid_t box, const std::vector<double>& edges, const std::string& unit) {
  const hsize_t d = edges.size();
  const hsize_t n[2] = {d, d};
  const auto m = edge_matrix(edges);
  hid_t s = H5Screate_simple(2, n, nullptr);
  hid_t ds = H5Dcreate2(box, "edges", H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data());
  if (!unit.empty()) attr_unit(ds, unit);
  H5Dclose(ds);
  H5Sclose(s);
}

void attr_double(hid_t obj, const char* name, double v) {
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(s);
}

// /parameters: the resolved scene as text, the run id, and the physical units of the trajectory
// (name and the scales of sigma, epsilon and the mass) when it has any.
void write_parameters(hid_t file, const std::filesystem::path& path, const std::string& scene_toml,
                      const std::string& run_id, const std::optional<PhysicalUnits>& units) {
  hid_t par = checked(group(file, "parameters"), path, "creating /parameters");
  hid_t t = text_type();
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t d = H5Dcreate2(par, "scene", t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const char* txt = scene_toml.c_str();
  const herr_t written = H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &txt);
  H5Dclose(d);
  H5Sclose(s);
  H5Tclose(t);
  check(written, path, "writing /parameters/scene");
  if (!run_id.empty()) attr_string(par, "run_id", run_id);
  if (units) {
    attr_string(par, "units", units->name);
    attr_double(par, "sigma_nm", units->sigma_nm);
    attr_double(par, "epsilon_kJ_per_mol", units->epsilon_kj_mol);
    attr_double(par, "mass_u", units->mass_u);
    attr_double(par, "tau_ps", units->tau_ps());
  }
  H5Gclose(par);
}

// ---- continuing a file ----------------------------------------------------------------------

hid_t open_to_continue(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file))
    throw RunError(fmt::format("{}: the output file to continue does not exist", file.string()));
  rewrite_copy(file);
  hid_t fapl = quiet_cache_fapl();
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, fapl);
  H5Pclose(fapl);
  if (f < 0)
    throw RunError(fmt::format("{}: cannot open the output file to continue it (damaged, e.g. by a full disk, or not "
                               "writable); go on into a new file with --restart CHECKPOINT -o NEW.h5",
                               file.string()));
  return f;
}

void mark_incomplete(hid_t file, const std::filesystem::path& path) {
  const int zero = 0;
  hid_t a = H5Aopen(file, "complete", H5P_DEFAULT);
  if (a < 0) throw RunError(fmt::format("{}: not a modmd output file (no 'complete' attribute)", path.string()));
  const herr_t r = H5Awrite(a, H5T_NATIVE_INT, &zero);
  H5Aclose(a);
  check(r, path, "marking the file incomplete");
}

std::vector<std::string> link_names(hid_t g) {
  H5G_info_t info;
  H5Gget_info(g, &info);
  std::vector<std::string> names;
  for (hsize_t k = 0; k < info.nlinks; ++k) {
    char name[512];
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, k, name, sizeof name, H5P_DEFAULT);
    names.emplace_back(name);
  }
  return names;
}

// Whether group `name` of `g` is to go: a time series the checkpoint does not know, or a group
// left empty once the summaries (mean, error) of a finished run are removed from it.
bool drop_after_summaries(hid_t g, const std::string& name, bool known_series) {
  hid_t sub = H5Gopen2(g, name.c_str(), H5P_DEFAULT);
  const bool is_series = H5Lexists(sub, "step", H5P_DEFAULT) > 0 && H5Lexists(sub, "value", H5P_DEFAULT) > 0;
  for (const char* k : {"mean", "error"})
    if (H5Lexists(sub, k, H5P_DEFAULT) > 0) H5Ldelete(sub, k, H5P_DEFAULT);
  H5G_info_t si;
  H5Gget_info(sub, &si);
  H5Gclose(sub);
  return (is_series && !known_series) || si.nlinks == 0;
}

// Removes what the checkpoint does not know below `parent`: series created after it, and the
// summaries of a finished run, which the continued run writes again.
void remove_extra(hid_t file, const std::string& parent, const std::map<std::string, std::uint64_t>& rows) {
  if (H5Lexists(file, parent.c_str(), H5P_DEFAULT) <= 0) return;
  hid_t g = H5Gopen2(file, parent.c_str(), H5P_DEFAULT);
  for (const auto& name : link_names(g)) {
    H5O_info_t oi;
    H5Oget_info_by_name(g, name.c_str(), &oi, H5P_DEFAULT);
    if (oi.type != H5O_TYPE_GROUP) continue;
    if (drop_after_summaries(g, name, rows.count(parent + "/" + name) > 0)) H5Ldelete(g, name.c_str(), H5P_DEFAULT);
  }
  H5Gclose(g);
}

// The length-like values of a frame in the output's units: a scaled copy in `buf`, or `x` itself
// in reduced units.
const double* scaled(const double* x, std::size_t count, double scale, std::vector<double>& buf) {
  if (!x || scale == 1.0) return x;
  buf.assign(x, x + count);
  for (double& v : buf) v *= scale;
  return buf.data();
}

}  // namespace

H5mdWriter::H5mdWriter(const std::filesystem::path& file, int dimension, const std::string& author,
                       const std::string& scene_toml, const std::vector<bool>& periodic, bool time_dependent_box,
                       const std::vector<double>& box_edges, const std::string& run_id,
                       const std::optional<PhysicalUnits>& units)
    : path_(file), dim_(dimension), units_(units) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions with the path
  file_ = create_file(file);
  attr_int(file_, "complete", {0}, true);
  write_h5md_group(file_, path_, author);
  hid_t box = checked(group(file_, "particles/all/box"), path_, "creating the box group");
  attr_int(box, "dimension", {dimension}, true);
  attr_boundary(box, periodic);
  if (!time_dependent_box) {
    std::vector<double> edges = box_edges;
    for (double& e : edges) e *= length_scale();
    write_fixed_edges(box, edges, unit_text(Quantity::length));
  }
  H5Gclose(box);
  write_parameters(file_, path_, scene_toml, run_id, units_);
  flush();
}

H5mdWriter::H5mdWriter(const std::filesystem::path& file, int dimension,
                       const std::map<std::string, std::uint64_t>& rows, const std::optional<PhysicalUnits>& units)
    : path_(file), dim_(dimension), units_(units) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = open_to_continue(file);
  mark_incomplete(file_, path_);
  for (const char* parent : {"observables", "particles/all", "particles/all/box"}) remove_extra(file_, parent, rows);
  for (const auto& [path, n] : rows) series_.emplace(path, reopen_series(path, n));
  flush();
}

// Series `path` of the file being continued, cut back to its first `n` rows.
std::unique_ptr<H5mdWriter::Series> H5mdWriter::reopen_series(const std::string& path, std::uint64_t n) {
  if (H5Lexists(file_, path.c_str(), H5P_DEFAULT) <= 0)
    throw RunError(fmt::format("{}: has no time series '{}', which the checkpoint recorded: it is not the output "
                               "that belongs to the checkpoint",
                               path_.string(), path));
  auto s = std::make_unique<Series>();
  s->g = checked(H5Gopen2(file_, path.c_str(), H5P_DEFAULT), path_, "opening a time series");
  s->step = checked(H5Dopen2(s->g, "step", H5P_DEFAULT), path_, "opening a series' step");
  s->time = checked(H5Dopen2(s->g, "time", H5P_DEFAULT), path_, "opening a series' time");
  s->value = checked(H5Dopen2(s->g, "value", H5P_DEFAULT), path_, "opening a series' value");
  s->type = H5Dget_type(s->value);
  s->own_type = true;
  hid_t sp = H5Dget_space(s->value);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(sp)));
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  H5Sclose(sp);
  if (dims[0] < n)
    throw RunError(fmt::format("{}: time series '{}' has {} rows, the checkpoint needs {}", path_.string(), path,
                               dims[0], n));
  s->rec.assign(dims.begin() + 1, dims.end());
  s->cut(n);
  return s;
}

double H5mdWriter::length_scale() const { return units_ ? units_->sigma_nm : 1.0; }

// The H5MD unit attribute (MDAnalysis' spelling) of a trajectory quantity: "" in reduced units.
std::string H5mdWriter::unit_text(Quantity q) const {
  if (!units_) return "";
  switch (q) {
    case Quantity::length: return "nm";
    case Quantity::time: return "ps";
    case Quantity::velocity: return "nm ps-1";
  }
  return "";
}

std::map<std::string, std::uint64_t> H5mdWriter::rows() const {
  std::map<std::string, std::uint64_t> out;
  for (const auto& [path, s] : series_) out[path] = s->n;
  return out;
}

H5mdWriter::~H5mdWriter() {
  series_.clear();
  if (file_ >= 0) H5Fclose(file_);
}

H5mdWriter::Series& H5mdWriter::series(const std::string& path, int, const std::vector<std::uint64_t>& shape,
                                       std::int64_t type, const std::string& unit, const std::string& time_unit) {
  auto it = series_.find(path);
  if (it != series_.end()) return *it->second;
  auto s = std::make_unique<Series>();
  s->g = checked(group(file_, path), path_, "creating a time series group");
  s->type = type;
  for (auto x : shape) s->rec.push_back(x);
  s->step = extendable(s->g, "step", H5T_NATIVE_INT64, {});
  s->time = extendable(s->g, "time", H5T_NATIVE_DOUBLE, {});
  s->value = checked(extendable(s->g, "value", type, s->rec), path_, "creating a dataset");
  if (!unit.empty()) attr_unit(s->value, unit);
  if (!time_unit.empty()) attr_unit(s->time, time_unit);
  return *series_.emplace(path, std::move(s)).first->second;
}

// A frame of /particles/all: positions, radii and box in nm, times in ps and velocities in nm/ps
// when the output has physical units (scaled copies: frames are rare), else as simulated.
void H5mdWriter::write_frame(const Frame& f) {
  const std::uint64_t n = f.n, d = static_cast<std::uint64_t>(dim_);
  const double t = f.time * (units_ ? units_->tau_ps() : 1.0);
  const std::string L = unit_text(Quantity::length), T = unit_text(Quantity::time);
  std::vector<double> buf;
  auto particle_series = [&](const char* name, const std::vector<std::uint64_t>& shape, std::int64_t type,
                             const std::string& unit) -> Series& {
    return series(std::string("particles/all/") + name, static_cast<int>(shape.size()), shape, type, unit, T);
  };
  particle_series("position", {n, d}, H5T_NATIVE_DOUBLE, L)
      .add(f.step, t, scaled(f.position, n * d, length_scale(), buf), path_);
  if (f.velocity)
    particle_series("velocity", {n, d}, H5T_NATIVE_DOUBLE, unit_text(Quantity::velocity))
        .add(f.step, t, scaled(f.velocity, n * d, units_ ? units_->velocity_nm_ps() : 1.0, buf), path_);
  if (f.image) particle_series("image", {n, d}, H5T_NATIVE_INT32, "").add(f.step, t, f.image, path_);
  if (f.id) particle_series("id", {n}, H5T_NATIVE_INT64, "").add(f.step, t, f.id, path_);
  if (f.radius)
    particle_series("radius", {n}, H5T_NATIVE_DOUBLE, L)
        .add(f.step, t, scaled(f.radius, n, length_scale(), buf), path_);
  for (const auto& [name, data] : f.fields)
    particle_series(name.c_str(), {n}, H5T_NATIVE_DOUBLE, "").add(f.step, t, data, path_);
  if (f.box_edges) {
    const double* e = scaled(f.box_edges, d, length_scale(), buf);
    const auto m = edge_matrix(std::vector<double>(e, e + d));
    particle_series("box/edges", {d, d}, H5T_NATIVE_DOUBLE, L).add(f.step, t, m.data(), path_);
  }
}

void H5mdWriter::scalar(const std::string& name, std::uint64_t step, double time, double value,
                        const std::string& unit) {
  series("observables/" + name, 0, {}, H5T_NATIVE_DOUBLE, unit).add(step, time, &value, path_);
}
void H5mdWriter::vector(const std::string& name, std::uint64_t step, double time, std::span<const double> v,
                        const std::string& unit) {
  auto& s = series("observables/" + name, 1, {v.size()}, H5T_NATIVE_DOUBLE, unit);
  if (s.rec.size() != 1 || s.rec[0] != v.size())
    throw RunError(fmt::format("observable '{}' changed its length to {}", name, v.size()));
  s.add(step, time, v.data(), path_);
}

void H5mdWriter::summary(const std::string& name, double mean, double error, std::uint64_t block,
                         const std::string& unit) {
  hid_t g = checked(group(file_, "observables/" + name), path_, "creating an observable group");
  for (auto [key, v] : {std::pair<const char*, double>{"mean", mean}, {"error", error}}) {
    if (H5Lexists(g, key, H5P_DEFAULT) > 0) continue;
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t d = checked(H5Dcreate2(g, key, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), path_,
                      "creating a summary dataset");
    check(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v), path_, "writing a summary");
    if (!unit.empty()) attr_unit(d, unit);
    if (key[0] == 'e') attr_int(d, "block", {static_cast<int>(block)}, true);
    H5Dclose(d);
    H5Sclose(s);
  }
  H5Gclose(g);
}

std::filesystem::path H5mdWriter::journal_of(const std::filesystem::path& file) { return journal::journal_path(file); }

H5mdWriter::Identity H5mdWriter::identity(const std::filesystem::path& file) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!std::filesystem::exists(file)) throw RunError(fmt::format("{}: the output file does not exist", file.string()));
  journal::recover(file);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw RunError(fmt::format("{}: cannot open the output file: {}", file.string(), open_failure(file)));
  Identity id;
  if (H5Aexists_by_name(f, "parameters", "run_id", H5P_DEFAULT) > 0) id.run_id = read_attr_string(f, "parameters", "run_id");
  if (H5Lexists(f, "parameters/scene", H5P_DEFAULT) > 0) id.scene = read_text_dataset(f, "parameters/scene");
  if (H5Lexists(f, "particles/all/position/value", H5P_DEFAULT) > 0) {
    const hid_t d = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
    const hid_t sp = H5Dget_space(d);
    hsize_t dims[3] = {0, 0, 0};
    if (H5Sget_simple_extent_ndims(sp) == 3) H5Sget_simple_extent_dims(sp, dims, nullptr);
    id.particles = dims[1];
    H5Sclose(sp);
    H5Dclose(d);
  }
  H5Fclose(f);
  return id;
}

void H5mdWriter::flush(bool durable) { check(journal::flush(file_, durable), path_, "flushing"); }

void H5mdWriter::mark_complete() {
  const int one = 1;
  hid_t a = H5Aopen(file_, "complete", H5P_DEFAULT);
  check(H5Awrite(a, H5T_NATIVE_INT, &one), path_, "marking the file complete");
  H5Aclose(a);
  flush(true);
}

}  // namespace modmd
