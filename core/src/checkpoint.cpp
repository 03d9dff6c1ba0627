// Checkpoint files: one HDF5 file per checkpoint, written to a temporary name, fsynced and
// renamed, so that a crash at any moment leaves the last complete checkpoint readable.
//   /            attrs format = "modmd-checkpoint", version (2), dimension, step, time, exact,
//                run_id, scene_hash, checksum
//   /scene       the resolved scene (text)
//   /particles   x v f inv_mass id [image] fields/<name> (attr components); attrs n, next_id,
//                generation, checksum
//   /box         lengths, periodic; attr checksum
//   /pipeline    counters, potential, guard; series/<name> (attr unit); output/{names,rows}
//                (attr file); attr checksum
//   /components/<label>  attrs plugin, checksum; rng (4 x u64); state/<key> (double, uint64 or
//                int64 arrays)
// Each checksum covers the values of its part as the pipeline holds them (the root's: the
// identity, step, time, scene and the names of the components), so the reader checks exactly
// what it read. Version 1 (no run_id, no checksums) is still read, marked legacy.
#include "modmd/checkpoint.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <hdf5.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <type_traits>

#include "checksum.hpp"
#include "fsync.hpp"
#include "journal_vfd.hpp"
#include "modmd/error.hpp"

namespace modmd {
namespace fs = std::filesystem;

namespace {

struct Ctx {
  fs::path path;
  // (with the system's reason when the file driver saw a failed call, e.g. a full disk)
  [[noreturn]] void fail(const std::string& what) const {
    const std::string why = journal::failure_reason(path);
    throw RunError(fmt::format("{}: {}{}", path.string(), what, why.empty() ? "" : ": " + why));
  }
  hid_t ok(hid_t h, const std::string& what) const {
    if (h < 0) fail("HDF5 error while " + what);
    return h;
  }
  void check(herr_t r, const std::string& what) const {
    if (r < 0) fail("HDF5 error while " + what);
  }
};

template <class T>
hid_t h5type();
template <>
hid_t h5type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t h5type<std::uint64_t>() { return H5T_NATIVE_UINT64; }
template <>
hid_t h5type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <>
hid_t h5type<std::int32_t>() { return H5T_NATIVE_INT32; }

hid_t make_group(const Ctx& c, hid_t parent, const std::string& name) {
  return c.ok(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating group " + name);
}

template <class T>
void put(const Ctx& c, hid_t g, const std::string& name, const std::vector<T>& v, std::size_t cols = 1) {
  hsize_t dims[2] = {cols > 1 ? v.size() / cols : v.size(), cols};
  hid_t s = H5Screate_simple(cols > 1 ? 2 : 1, dims, nullptr);
  hid_t d = c.ok(H5Dcreate2(g, name.c_str(), h5type<T>(), s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                 "creating dataset " + name);
  const herr_t r = v.empty() ? 0 : H5Dwrite(d, h5type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(s);
  c.check(r, "writing a dataset");
}

template <class T>
void attr(const Ctx& c, hid_t obj, const char* name, T v) {
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = c.ok(H5Acreate2(obj, name, h5type<T>(), s, H5P_DEFAULT, H5P_DEFAULT), std::string("creating attribute ") + name);
  const herr_t r = H5Awrite(a, h5type<T>(), &v);
  H5Aclose(a);
  H5Sclose(s);
  c.check(r, "writing an attribute");
}

void attr_text(const Ctx& c, hid_t obj, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = c.ok(H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT), std::string("creating attribute ") + name);
  const char* p = v.c_str();
  const herr_t r = H5Awrite(a, t, &p);
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
  c.check(r, "writing an attribute");
}

void put_text(const Ctx& c, hid_t g, const std::string& name, const std::vector<std::string>& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  hsize_t n = v.size();
  hid_t s = H5Screate_simple(1, &n, nullptr);
  hid_t d = c.ok(H5Dcreate2(g, name.c_str(), t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "creating " + name);
  std::vector<const char*> p;
  for (const auto& x : v) p.push_back(x.c_str());
  const herr_t r = n ? H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) : 0;
  H5Dclose(d);
  H5Sclose(s);
  H5Tclose(t);
  c.check(r, "writing strings");
}

// ---- reading ----
bool exists(hid_t g, const std::string& name) { return H5Lexists(g, name.c_str(), H5P_DEFAULT) > 0; }

template <class T>
std::vector<T> get(const Ctx& c, hid_t g, const std::string& name) {
  if (!exists(g, name)) c.fail("is not a complete checkpoint: no dataset '" + name + "'");
  hid_t d = c.ok(H5Dopen2(g, name.c_str(), H5P_DEFAULT), "opening " + name);
  hid_t s = H5Dget_space(d);
  const hssize_t n = H5Sget_simple_extent_npoints(s);
  std::vector<T> v(n > 0 ? static_cast<std::size_t>(n) : 0);
  const herr_t r = v.empty() ? 0 : H5Dread(d, h5type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  c.check(r, "reading " + name);
  return v;
}

template <class T>
T get_attr(const Ctx& c, hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) c.fail(std::string("is not a modmd checkpoint: no attribute '") + name + "'");
  hid_t a = c.ok(H5Aopen(obj, name, H5P_DEFAULT), std::string("opening attribute ") + name);
  T v{};
  const herr_t r = H5Aread(a, h5type<T>(), &v);
  H5Aclose(a);
  c.check(r, "reading an attribute");
  return v;
}

std::string get_attr_text(const Ctx& c, hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) c.fail(std::string("no attribute '") + name + "'");
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  char* p = nullptr;
  const herr_t r = H5Aread(a, t, &p);
  std::string out = p ? p : "";
  if (p) H5free_memory(p);
  H5Tclose(t);
  H5Aclose(a);
  c.check(r, "reading a text attribute");
  return out;
}

std::vector<std::string> get_text(const Ctx& c, hid_t g, const std::string& name) {
  hid_t d = c.ok(H5Dopen2(g, name.c_str(), H5P_DEFAULT), "opening " + name);
  hid_t s = H5Dget_space(d);
  const hssize_t n = H5Sget_simple_extent_npoints(s);
  std::vector<char*> p(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), nullptr);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  const herr_t r = p.empty() ? 0 : H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
  std::vector<std::string> out;
  for (char* x : p) {
    out.emplace_back(x ? x : "");
    if (x) H5free_memory(x);
  }
  H5Tclose(t);
  H5Sclose(s);
  H5Dclose(d);
  c.check(r, "reading strings");
  return out;
}

// ---- checksums ----
class DatasetHash {
 public:
  template <class T>
    requires std::is_arithmetic_v<T>
  DatasetHash& add(T v) {
    c_.add(reinterpret_cast<const unsigned char*>(&v), sizeof v);
    return *this;
  }
  template <class T>
  DatasetHash& add(const std::vector<T>& v) {
    add(v.size());
    if (!v.empty()) c_.add(reinterpret_cast<const unsigned char*>(v.data()), v.size() * sizeof(T));
    return *this;
  }
  DatasetHash& add(const std::string& s) {
    add(s.size());
    c_.add(reinterpret_cast<const unsigned char*>(s.data()), s.size());
    return *this;
  }
  std::uint64_t value() const { return c_.value(); }

 private:
  Checksum c_;
};

std::uint64_t root_hash(const CheckpointData& d) {
  DatasetHash g;
  g.add(d.run_id).add(d.dimension).add(d.step).add(d.time).add(d.exact).add(d.scene);
  for (const auto& [label, comp] : d.components) g.add(label);
  return g.value();
}
std::uint64_t particles_hash(const CheckpointData& d) {
  DatasetHash g;
  g.add(d.n).add(d.next_id).add(d.generation).add(d.x).add(d.v).add(d.f).add(d.inv_mass).add(d.id).add(d.image);
  for (const auto& [name, fld] : d.fields) g.add(name).add(fld.first).add(fld.second);
  return g.value();
}
std::uint64_t box_hash(const CheckpointData& d) { return DatasetHash().add(d.box_lengths).add(d.box_periodic).value(); }
std::uint64_t pipeline_hash(const CheckpointData& d) {
  DatasetHash g;
  g.add(d.evaluations).add(d.builds).add(d.final_step).add(d.potential_energy).add(d.virial).add(d.guard_energy);
  for (const auto& [name, s] : d.series) g.add(name).add(s.first).add(s.second);
  g.add(d.output_file);
  for (const auto& [name, rows] : d.output_lengths) g.add(name).add(rows);
  return g.value();
}
std::uint64_t component_hash(const std::string& label, const CheckpointData::Component& comp) {
  DatasetHash g;
  g.add(label).add(comp.plugin);
  for (std::uint64_t w : comp.rng) g.add(w);
  for (const auto& [key, val] : comp.state.items()) {
    g.add(key).add(val.index());
    std::visit([&](const auto& vec) { g.add(vec); }, val);
  }
  return g.value();
}

void write_root(const Ctx& c, hid_t f, const CheckpointData& d) {
  attr_text(c, f, "format", "modmd-checkpoint");
  attr<std::int64_t>(c, f, "version", 2);
  attr<std::int64_t>(c, f, "dimension", d.dimension);
  attr<std::uint64_t>(c, f, "step", d.step);
  attr<double>(c, f, "time", d.time);
  attr<std::int64_t>(c, f, "exact", d.exact ? 1 : 0);
  attr_text(c, f, "run_id", d.run_id);
  attr_text(c, f, "scene_hash", scene_hash(d.scene));
  attr<std::uint64_t>(c, f, "checksum", root_hash(d));
  put_text(c, f, "scene", {d.scene});
}

void write_particles(const Ctx& c, hid_t f, const CheckpointData& d) {
  const std::size_t D = static_cast<std::size_t>(d.dimension);
  hid_t p = make_group(c, f, "particles");
  attr<std::uint64_t>(c, p, "checksum", particles_hash(d));
  attr<std::uint64_t>(c, p, "n", d.n);
  attr<std::int64_t>(c, p, "next_id", d.next_id);
  attr<std::uint64_t>(c, p, "generation", d.generation);
  put(c, p, "x", d.x, D);
  put(c, p, "v", d.v, D);
  put(c, p, "f", d.f, D);
  put(c, p, "inv_mass", d.inv_mass);
  put(c, p, "id", d.id);
  if (!d.image.empty()) put(c, p, "image", d.image, D);
  hid_t fl = make_group(c, p, "fields");
  for (const auto& [name, fld] : d.fields) {
    put(c, fl, name, fld.second);
    hid_t ds = H5Dopen2(fl, name.c_str(), H5P_DEFAULT);
    attr<std::int64_t>(c, ds, "components", fld.first);
    H5Dclose(ds);
  }
  H5Gclose(fl);
  H5Gclose(p);
}

void write_box(const Ctx& c, hid_t f, const CheckpointData& d) {
  hid_t b = make_group(c, f, "box");
  attr<std::uint64_t>(c, b, "checksum", box_hash(d));
  put(c, b, "lengths", d.box_lengths);
  put(c, b, "periodic", d.box_periodic);
  H5Gclose(b);
}

void write_series(const Ctx& c, hid_t pl, const CheckpointData& d) {
  hid_t se = make_group(c, pl, "series");
  for (const auto& [name, s] : d.series) {
    put(c, se, name, s.first);
    hid_t ds = H5Dopen2(se, name.c_str(), H5P_DEFAULT);
    attr_text(c, ds, "unit", s.second);
    H5Dclose(ds);
  }
  H5Gclose(se);
}

void write_output_lengths(const Ctx& c, hid_t pl, const CheckpointData& d) {
  hid_t o = make_group(c, pl, "output");
  attr_text(c, o, "file", d.output_file);
  std::vector<std::string> names;
  std::vector<std::uint64_t> rows;
  for (const auto& [k, n] : d.output_lengths) {
    names.push_back(k);
    rows.push_back(n);
  }
  put_text(c, o, "names", names);
  put(c, o, "rows", rows);
  H5Gclose(o);
}

void write_pipeline(const Ctx& c, hid_t f, const CheckpointData& d) {
  hid_t pl = make_group(c, f, "pipeline");
  attr<std::uint64_t>(c, pl, "checksum", pipeline_hash(d));
  put(c, pl, "counters", std::vector<std::uint64_t>{d.evaluations, d.builds, d.final_step});
  put(c, pl, "potential", std::vector<double>{d.potential_energy, d.virial});
  put(c, pl, "guard", std::vector<double>{d.guard_energy});
  write_series(c, pl, d);
  write_output_lengths(c, pl, d);
  H5Gclose(pl);
}

void write_components(const Ctx& c, hid_t f, const CheckpointData& d) {
  hid_t cs = make_group(c, f, "components");
  for (const auto& [label, comp] : d.components) {
    hid_t g = make_group(c, cs, label);
    attr<std::uint64_t>(c, g, "checksum", component_hash(label, comp));
    attr_text(c, g, "plugin", comp.plugin);
    put(c, g, "rng", std::vector<std::uint64_t>(comp.rng.begin(), comp.rng.end()));
    hid_t st = make_group(c, g, "state");
    for (const auto& [key, val] : comp.state.items())
      std::visit([&, &k = key](const auto& vec) { put(c, st, k, vec); }, val);  // clang < 16: no structured-binding captures
    H5Gclose(st);
    H5Gclose(g);
  }
  H5Gclose(cs);
}

void write_contents(const Ctx& c, hid_t f, const CheckpointData& d) {
  write_root(c, f, d);
  write_particles(c, f, d);
  write_box(c, f, d);
  write_pipeline(c, f, d);
  write_components(c, f, d);
}

// Through the journaled driver (plain POSIX writes for a new file) so that a failed write names
// the system's reason (journal::failure_reason).
void write_file(const Ctx& c, const CheckpointData& d) {
  const hid_t fapl = journal::fapl();
  const hid_t f = H5Fcreate(c.path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  H5Pclose(fapl);
  if (f < 0) c.fail("cannot create the checkpoint file");
  try {
    write_contents(c, f, d);
  } catch (...) {
    H5Fclose(f);
    throw;
  }
  c.check(H5Fclose(f), "writing the file (at its close)");
}

// A checkpoint opened for reading (closed with the object); RunError when the file is missing,
// not HDF5 or not a modmd checkpoint.
struct CheckpointFile {
  hid_t id;
  explicit CheckpointFile(const Ctx& c) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    if (!fs::exists(c.path)) c.fail("no such checkpoint file");
    id = H5Fopen(c.path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (id < 0) c.fail("cannot open as HDF5 (not a checkpoint, or damaged)");
    if (H5Aexists(id, "format") <= 0 || get_attr_text(c, id, "format") != "modmd-checkpoint") {
      H5Fclose(id);
      c.fail("is not a modmd checkpoint (no format = \"modmd-checkpoint\" attribute)");
    }
  }
  CheckpointFile(const CheckpointFile&) = delete;
  CheckpointFile& operator=(const CheckpointFile&) = delete;
  ~CheckpointFile() { H5Fclose(id); }
};

// Each part's checksum against the values read (version 2).
void verify(const Ctx& c, hid_t f, const CheckpointData& d) {
  auto expect = [&](hid_t obj, const std::string& part, std::uint64_t value) {
    if (H5Aexists(obj, "checksum") <= 0 || get_attr<std::uint64_t>(c, obj, "checksum") != value)
      c.fail(fmt::format("is damaged: the contents of {} do not match their checksum (the file was changed after it "
                         "was written)",
                         part));
  };
  auto in_group = [&](const std::string& path, std::uint64_t value) {
    const hid_t g = c.ok(H5Gopen2(f, path.c_str(), H5P_DEFAULT), "opening " + path);
    struct Closer {
      hid_t g;
      ~Closer() { H5Gclose(g); }
    } closer{g};
    expect(g, path, value);
  };
  expect(f, "/ (the run id, step, time, scene and the list of components)", root_hash(d));
  in_group("/particles", particles_hash(d));
  in_group("/box", box_hash(d));
  in_group("/pipeline", pipeline_hash(d));
  for (const auto& [label, comp] : d.components) in_group("/components/" + label, component_hash(label, comp));
}

// The names of a group's links in name order.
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

// The root's attributes and the scene; RunError for a version this build does not read.
void read_root(const Ctx& c, hid_t f, CheckpointData& d) {
  const auto version = get_attr<std::int64_t>(c, f, "version");
  if (version != 1 && version != 2)
    c.fail(fmt::format("was written by an incompatible modmd (checkpoint version {}; this one reads 1 and 2)", version));
  d.legacy = version == 1;
  if (!d.legacy) d.run_id = get_attr_text(c, f, "run_id");
  d.dimension = static_cast<int>(get_attr<std::int64_t>(c, f, "dimension"));
  d.step = get_attr<std::uint64_t>(c, f, "step");
  d.time = get_attr<double>(c, f, "time");
  d.exact = get_attr<std::int64_t>(c, f, "exact") != 0;
  d.scene = get_text(c, f, "scene").at(0);
}

void read_fields(const Ctx& c, hid_t p, CheckpointData& d) {
  hid_t fl = c.ok(H5Gopen2(p, "fields", H5P_DEFAULT), "opening /particles/fields");
  for (const std::string& name : link_names(fl)) {
    hid_t ds = H5Dopen2(fl, name.c_str(), H5P_DEFAULT);
    const auto comps = get_attr<std::int64_t>(c, ds, "components");
    H5Dclose(ds);
    d.fields[name] = {static_cast<int>(comps), get<double>(c, fl, name)};
  }
  H5Gclose(fl);
}

void read_particles(const Ctx& c, hid_t f, CheckpointData& d) {
  const std::size_t D = static_cast<std::size_t>(d.dimension);
  hid_t p = c.ok(H5Gopen2(f, "particles", H5P_DEFAULT), "opening /particles");
  d.n = get_attr<std::uint64_t>(c, p, "n");
  d.next_id = get_attr<std::int64_t>(c, p, "next_id");
  d.generation = get_attr<std::uint64_t>(c, p, "generation");
  d.x = get<double>(c, p, "x");
  d.v = get<double>(c, p, "v");
  d.f = get<double>(c, p, "f");
  d.inv_mass = get<double>(c, p, "inv_mass");
  d.id = get<std::int64_t>(c, p, "id");
  if (exists(p, "image")) d.image = get<std::int32_t>(c, p, "image");
  if (d.x.size() != d.n * D || d.v.size() != d.n * D || d.f.size() != d.n * D || d.inv_mass.size() != d.n ||
      d.id.size() != d.n || (!d.image.empty() && d.image.size() != d.n * D))
    c.fail("particle arrays have inconsistent lengths");
  read_fields(c, p, d);
  H5Gclose(p);
}

void read_box(const Ctx& c, hid_t f, CheckpointData& d) {
  const std::size_t D = static_cast<std::size_t>(d.dimension);
  hid_t b = c.ok(H5Gopen2(f, "box", H5P_DEFAULT), "opening /box");
  d.box_lengths = get<double>(c, b, "lengths");
  d.box_periodic = get<std::int64_t>(c, b, "periodic");
  H5Gclose(b);
  if (d.box_lengths.size() != D || d.box_periodic.size() != D) c.fail("box arrays do not match the dimension");
}

void read_series(const Ctx& c, hid_t pl, CheckpointData& d) {
  hid_t se = c.ok(H5Gopen2(pl, "series", H5P_DEFAULT), "opening /pipeline/series");
  for (const std::string& name : link_names(se)) {
    hid_t ds = H5Dopen2(se, name.c_str(), H5P_DEFAULT);
    const std::string unit = get_attr_text(c, ds, "unit");
    H5Dclose(ds);
    d.series[name] = {get<double>(c, se, name), unit};
  }
  H5Gclose(se);
}

void read_output_lengths(const Ctx& c, hid_t pl, CheckpointData& d) {
  hid_t o = c.ok(H5Gopen2(pl, "output", H5P_DEFAULT), "opening /pipeline/output");
  d.output_file = get_attr_text(c, o, "file");
  const auto names = get_text(c, o, "names");
  const auto rows = get<std::uint64_t>(c, o, "rows");
  if (names.size() != rows.size()) c.fail("malformed /pipeline/output");
  for (std::size_t k = 0; k < names.size(); ++k) d.output_lengths[names[k]] = rows[k];
  H5Gclose(o);
}

// Counters and energies (the guard's energy from version 2 on), series, output lengths.
void read_pipeline(const Ctx& c, hid_t f, CheckpointData& d) {
  hid_t pl = c.ok(H5Gopen2(f, "pipeline", H5P_DEFAULT), "opening /pipeline");
  const auto cnt = get<std::uint64_t>(c, pl, "counters");
  const auto pot = get<double>(c, pl, "potential");
  if (cnt.size() != 3 || pot.size() != 2) c.fail("malformed /pipeline counters");
  d.evaluations = cnt[0];
  d.builds = cnt[1];
  d.final_step = cnt[2];
  d.potential_energy = pot[0];
  d.virial = pot[1];
  if (!d.legacy) {
    const auto guard = get<double>(c, pl, "guard");
    if (guard.size() != 1) c.fail("malformed /pipeline/guard");
    d.guard_energy = guard[0];
  }
  read_series(c, pl, d);
  read_output_lengths(c, pl, d);
  H5Gclose(pl);
}

// A component's state: each dataset as double, int64 or uint64 by its stored type.
StateArchive read_state(const Ctx& c, hid_t g) {
  StateArchive state;
  hid_t st = H5Gopen2(g, "state", H5P_DEFAULT);
  for (const std::string& key : link_names(st)) {
    hid_t ds = H5Dopen2(st, key.c_str(), H5P_DEFAULT);
    hid_t t = H5Dget_type(ds);
    const bool is_float = H5Tget_class(t) == H5T_FLOAT;
    const bool is_signed = H5Tget_sign(t) == H5T_SGN_2;
    H5Tclose(t);
    H5Dclose(ds);
    if (is_float) state.put(key, get<double>(c, st, key));
    else if (is_signed) state.put(key, get<std::int64_t>(c, st, key));
    else state.put(key, get<std::uint64_t>(c, st, key));
  }
  H5Gclose(st);
  return state;
}

CheckpointData::Component read_component(const Ctx& c, hid_t cs, const std::string& label) {
  hid_t g = H5Gopen2(cs, label.c_str(), H5P_DEFAULT);
  CheckpointData::Component comp;
  comp.plugin = get_attr_text(c, g, "plugin");
  const auto r = get<std::uint64_t>(c, g, "rng");
  if (r.size() != 4) c.fail("malformed random stream of " + label);
  for (int w = 0; w < 4; ++w) comp.rng[w] = r[w];
  comp.state = read_state(c, g);
  H5Gclose(g);
  return comp;
}

void read_components(const Ctx& c, hid_t f, CheckpointData& d) {
  hid_t cs = c.ok(H5Gopen2(f, "components", H5P_DEFAULT), "opening /components");
  for (const std::string& label : link_names(cs)) d.components[label] = read_component(c, cs, label);
  H5Gclose(cs);
}

}  // namespace

fs::path previous_checkpoint(const fs::path& file) {
  std::string name = file.filename().string();
  const std::string ext = ".ckpt.h5";
  if (name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0)
    name = name.substr(0, name.size() - ext.size()) + ".ckpt.prev.h5";
  else
    name += ".prev";
  return file.parent_path() / name;
}

void write_checkpoint(const fs::path& file, const CheckpointData& d) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const fs::path tmp = file.string() + ".tmp";
  Ctx c{tmp};
  try {
    write_file(c, d);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  fsync_path(tmp, false);
  std::error_code ec;
  if (fs::exists(file, ec)) {
    fs::rename(file, previous_checkpoint(file), ec);
    if (ec) throw RunError(fmt::format("{}: cannot keep the previous checkpoint: {}", file.string(), ec.message()));
  }
  fs::rename(tmp, file, ec);
  if (ec) throw RunError(fmt::format("{}: cannot move the new checkpoint into place: {}", file.string(), ec.message()));
  fsync_directory_of(file);
}

CheckpointData read_checkpoint(const fs::path& file) {
  const Ctx c{file};
  const CheckpointFile cf(c);
  CheckpointData d;
  read_root(c, cf.id, d);
  read_particles(c, cf.id, d);
  read_box(c, cf.id, d);
  read_pipeline(c, cf.id, d);
  read_components(c, cf.id, d);
  if (!d.legacy) verify(c, cf.id, d);
  return d;
}

CheckpointIdentity read_checkpoint_identity(const fs::path& file) {
  const Ctx c{file};
  const CheckpointFile cf(c);
  const hid_t f = cf.id;
  CheckpointIdentity id;
  if (H5Aexists(f, "run_id") > 0) id.run_id = get_attr_text(c, f, "run_id");
  if (H5Aexists(f, "scene_hash") > 0) id.scene_hash = get_attr_text(c, f, "scene_hash");
  id.dimension = static_cast<int>(get_attr<std::int64_t>(c, f, "dimension"));
  id.step = get_attr<std::uint64_t>(c, f, "step");
  const hid_t p = c.ok(H5Gopen2(f, "particles", H5P_DEFAULT), "opening /particles");
  id.n = get_attr<std::uint64_t>(c, p, "n");
  H5Gclose(p);
  const hid_t o = c.ok(H5Gopen2(f, "pipeline/output", H5P_DEFAULT), "opening /pipeline/output");
  id.output_file = get_attr_text(c, o, "file");
  H5Gclose(o);
  return id;
}

std::string scene_hash(const std::string& resolved_toml) {
  Checksum c;
  c.add(reinterpret_cast<const unsigned char*>(resolved_toml.data()), resolved_toml.size());
  return fmt::format("{:016x}", c.value());
}

}  // namespace modmd
