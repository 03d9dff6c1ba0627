// `modmd sweep SWEEP.toml`: parameter sweeps over any scene keys (docs/shear-transition.md).
// A sweep file names a base scene (relative to the sweep file), axes over scene keys (lists or
// ranges start:stop:count; Cartesian product or zipped; optional sub-sweeps with their own axes),
// replicas with independent seeds (system.seed), and per-run reductions (mean and block error
// over a final window of a time series; the last value of end-of-run observables). Each run is a
// separate process, `modmd run BASE --set ... -o DIR/runs/<id>.h5 -q --overwrite`, forked from this
// binary; `--workers N` run at once. A run whose output has the root attribute complete = 1 is
// skipped and its reductions read from the file, so a killed sweep continues where it stopped
// (only if it was the same run: base scene, overrides and seed, kept in <id>.h5.args).
// `--index I --of N` runs every N-th run from I (Slurm arrays); a run of the whole sweep after
// all shares collects the table. Results: DIR/<stem>.csv and DIR/<stem>.h5 (group /sweep, one
// dataset per column), one row per run in run order. Built with MPI and started by mpirun with
// more than one rank, rank 0 hands runs to the ranks dynamically (itself included: --workers
// runs at once on rank 0, default 1; one at a time on the others) and alone reads the outputs
// (a shared file system) and writes the table.
#include <fmt/format.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include <modmd/error.hpp>
#include <modmd/h5md_reader.hpp>
#include <modmd/observables.hpp>
#include <modmd/progress.hpp>
#include <modmd/scene.hpp>

#include "h5_table.hpp"

#ifdef MODMD_HAVE_MPI
#define OMPI_SKIP_MPICXX 1  // the C API only
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

#include <CLI/CLI.hpp>
#include <toml++/toml.h>

namespace modmd::app {

namespace {
namespace fs = std::filesystem;

struct SweepArgs {
  std::string file;
  std::string setting;
  std::string outdir;
  std::vector<std::string> overrides;
  unsigned workers = 0;
  long index = -1, of = 0;
  bool dry_run = false, quiet = false;
} args;

// One value of a parameter: the TOML text given to --set and the text written to the table.
struct Value {
  std::string toml;  // e.g. 0.25, "harmonic"
  std::string text;  // e.g. 0.25, harmonic
  bool numeric = true;
  double number = 0;
};

struct Axis {
  std::vector<std::string> keys;
  std::vector<std::string> names;               // table columns
  std::vector<std::vector<Value>> points;       // points[i][k]: value of keys[k] at point i
};

struct Point {  // one parameter combination (before replicas)
  std::vector<std::pair<std::string, Value>> params;  // column name, value
  std::vector<std::string> overrides;
};

struct Run {
  std::size_t index = 0;
  std::string id;
  Point point;
  long replica = 0;
  long seed = 0;
  std::string output;
  // results
  bool done = false, resumed = false;
  int status = 0;
  double seconds = std::nan("");
  std::map<std::string, double> values;
};

Value make_value(const toml::node& n, const std::string& where) {
  Value v;
  if (auto d = n.value_exact<double>()) {
    v.number = *d;
    v.toml = fmt::format("{}", *d);
    if (v.toml.find_first_of(".eEn") == std::string::npos) v.toml += ".0";
    v.text = fmt::format("{}", *d);
  } else if (auto i = n.value_exact<int64_t>()) {
    v.number = double(*i);
    v.toml = v.text = fmt::format("{}", *i);
  } else if (auto b = n.value_exact<bool>()) {
    v.number = *b ? 1 : 0;
    v.toml = v.text = *b ? "true" : "false";
  } else if (auto s = n.value_exact<std::string>()) {
    v.numeric = false;
    v.text = *s;
    v.toml = "\"" + *s + "\"";
  } else {
    throw RunError(fmt::format("{}: a value must be a number, a bool or a string", where));
  }
  return v;
}

std::vector<Value> parse_range(const std::string& r, const std::string& where) {
  // start:stop:count, both ends included
  double a, b;
  long n;
  char c1, c2;
  std::istringstream in(r);
  if (!(in >> a >> c1 >> b >> c2 >> n) || c1 != ':' || c2 != ':' || n < 1)
    throw RunError(fmt::format("{}: range \"{}\" is not start:stop:count (count >= 1)", where, r));
  std::vector<Value> out;
  for (long i = 0; i < n; ++i) {
    const double x = n == 1 ? a : a + (b - a) * double(i) / double(n - 1);
    const double xr = std::round(x * 1e12) / 1e12;  // 0.30000000000000004 -> 0.3
    Value v;
    v.number = xr;
    v.text = fmt::format("{}", xr);
    v.toml = v.text.find_first_of(".eEn") == std::string::npos ? v.text + ".0" : v.text;
    out.push_back(v);
  }
  return out;
}

std::vector<Axis> parse_axes(const toml::array* arr, const std::string& where) {
  std::vector<Axis> axes;
  if (!arr) return axes;
  for (std::size_t ai = 0; ai < arr->size(); ++ai) {
    const auto* t = arr->get(ai)->as_table();
    const std::string w = fmt::format("{}[{}]", where, ai);
    if (!t) throw RunError(w + ": an axis is a table");
    Axis ax;
    if (auto k = (*t)["key"].value<std::string>()) ax.keys.push_back(*k);
    if (auto ks = (*t)["keys"].as_array())
      for (auto& k : *ks) ax.keys.push_back(k.value_or(std::string()));
    if (ax.keys.empty()) throw RunError(w + ": needs key = \"section.N.key\" or keys = [...]");
    if (auto nm = (*t)["name"].value<std::string>()) ax.names.push_back(*nm);
    if (auto nms = (*t)["names"].as_array())
      for (auto& k : *nms) ax.names.push_back(k.value_or(std::string()));
    if (ax.names.empty()) ax.names = ax.keys;
    if (ax.names.size() != ax.keys.size()) throw RunError(w + ": names must match keys");
    if (auto r = (*t)["range"].value<std::string>()) {
      if (ax.keys.size() != 1) throw RunError(w + ": a range needs a single key");
      for (auto& v : parse_range(*r, w)) ax.points.push_back({v});
    } else if (auto vs = (*t)["values"].as_array()) {
      for (auto& n : *vs) {
        if (ax.keys.size() == 1) {
          ax.points.push_back({make_value(n, w)});
        } else {
          const auto* tuple = n.as_array();
          if (!tuple || tuple->size() != ax.keys.size())
            throw RunError(w + ": with several keys each value is an array of as many values");
          std::vector<Value> p;
          for (auto& e : *tuple) p.push_back(make_value(e, w));
          ax.points.push_back(p);
        }
      }
    } else {
      throw RunError(w + ": needs values = [...] or range = \"start:stop:count\"");
    }
    if (ax.points.empty()) throw RunError(w + ": no values");
    axes.push_back(std::move(ax));
  }
  return axes;
}

template <typename View>
std::vector<std::string> string_list(View n) {
  std::vector<std::string> v;
  if (auto a = n.as_array())
    for (auto& e : *a) v.push_back(e.value_or(std::string()));
  return v;
}

// The points of a list of axes: Cartesian product (last axis fastest) or zipped.
std::vector<Point> combine(const std::vector<Axis>& axes, bool zip, const std::string& where) {
  std::vector<Point> pts;
  if (axes.empty()) return {Point{}};
  auto add = [](Point& p, const Axis& ax, std::size_t i) {
    for (std::size_t k = 0; k < ax.keys.size(); ++k) {
      p.params.emplace_back(ax.names[k], ax.points[i][k]);
      p.overrides.push_back(ax.keys[k] + "=" + ax.points[i][k].toml);
    }
  };
  if (zip) {
    const std::size_t n = axes[0].points.size();
    for (auto& ax : axes)
      if (ax.points.size() != n) throw RunError(where + ": zipped axes must have equal lengths");
    for (std::size_t i = 0; i < n; ++i) {
      Point p;
      for (auto& ax : axes) add(p, ax, i);
      pts.push_back(p);
    }
    return pts;
  }
  std::vector<std::size_t> idx(axes.size(), 0);
  while (true) {
    Point p;
    for (std::size_t a = 0; a < axes.size(); ++a) add(p, axes[a], idx[a]);
    pts.push_back(p);
    std::size_t a = axes.size();
    while (a > 0) {
      --a;
      if (++idx[a] < axes[a].points.size()) break;
      idx[a] = 0;
      if (a == 0) return pts;
    }
  }
}

struct Sweep {
  fs::path scene;
  fs::path outdir;
  std::string stem;
  std::vector<Run> runs;
  std::vector<std::string> columns;  // parameter columns, in order of appearance
  std::vector<std::string> mean_obs, last_obs;
  double window = 0.5;
};

Sweep load_sweep(const SweepArgs& a) {
  toml::table doc;
  try {
    doc = toml::parse(read_scene_file(a.file), a.file);
  } catch (const toml::parse_error& e) {
    throw RunError(fmt::format("{}:{}:{}: {}", a.file, e.source().begin.line, e.source().begin.column, e.description()));
  } catch (const SceneError& e) {  // not a regular file, too long
    throw RunError(e.diagnostics.front().where + ": " + e.diagnostics.front().message);
  }
  Sweep s;
  const fs::path dir = fs::absolute(a.file).parent_path();
  const auto scene = doc["scene"].value<std::string>();
  if (!scene) throw RunError(a.file + ": needs scene = \"base.toml\" (relative to the sweep file)");
  s.scene = fs::path(*scene).is_absolute() ? fs::path(*scene) : dir / *scene;
  if (!fs::exists(s.scene)) throw RunError(fmt::format("{}: the base scene {} does not exist", a.file, s.scene.string()));

  std::vector<std::string> fixed = string_list(doc["set"]);
  long replicas = doc["replicas"].value_or(int64_t(1));
  long seed0 = doc["seed"].value_or(int64_t(1));
  std::string setting = a.setting.empty() ? doc["default_setting"].value_or(std::string()) : a.setting;
  if (!setting.empty()) {
    const auto* st = doc["settings"][setting].as_table();
    if (!st) throw RunError(fmt::format("{}: no [settings.{}]", a.file, setting));
    for (auto& o : string_list((*st)["set"])) fixed.push_back(o);
    replicas = (*st)["replicas"].value_or(int64_t(replicas));
  }
  for (auto& o : a.overrides) fixed.push_back(o);
  if (replicas < 1) throw RunError(a.file + ": replicas must be >= 1");

  const bool zip = doc["mode"].value_or(std::string("product")) == "zip";
  if (auto m = doc["mode"].value<std::string>(); m && *m != "zip" && *m != "product")
    throw RunError(a.file + ": mode is \"product\" or \"zip\"");
  const auto axes = parse_axes(doc["axis"].as_array(), "axis");
  std::vector<Point> points;
  if (auto subs = doc["subsweep"].as_array()) {
    for (std::size_t i = 0; i < subs->size(); ++i) {
      const auto* t = subs->get(i)->as_table();
      const std::string w = fmt::format("subsweep[{}]", i);
      if (!t) throw RunError(w + ": a table");
      auto all = axes;
      for (auto& ax : parse_axes((*t)["axis"].as_array(), w + ".axis")) all.push_back(ax);
      const bool z = (*t)["mode"].value_or(std::string(zip ? "zip" : "product")) == "zip";
      const auto sub_set = string_list((*t)["set"]);
      for (auto p : combine(all, z, w)) {
        p.overrides.insert(p.overrides.begin(), sub_set.begin(), sub_set.end());
        points.push_back(p);
      }
    }
  } else {
    points = combine(axes, zip, "axis");
  }

  const auto* red = doc["reduce"].as_table();
  if (red) {
    s.window = (*red)["window"].value_or(0.5);
    s.mean_obs = string_list((*red)["mean"]);
    s.last_obs = string_list((*red)["last"]);
  }
  if (!(s.window > 0 && s.window <= 1)) throw RunError(a.file + ": reduce.window is in (0, 1]");

  s.stem = fs::path(a.file).stem().string() + (setting.empty() ? "" : "-" + setting);
  if (!a.outdir.empty()) s.outdir = a.outdir;
  else if (auto o = doc["output"].value<std::string>()) s.outdir = *o + (setting.empty() ? "" : "-" + setting);
  else s.outdir = s.stem;
  s.outdir = fs::absolute(s.outdir);

  const std::size_t total = points.size() * std::size_t(replicas);
  const int width = std::max(4, int(std::to_string(total).size()));
  std::size_t k = 0;
  for (const auto& p : points)
    for (long r = 0; r < replicas; ++r, ++k) {
      Run run;
      run.index = k;
      run.id = fmt::format("r{:0{}}", k, width);
      run.point = p;
      run.point.overrides.insert(run.point.overrides.begin(), fixed.begin(), fixed.end());
      run.replica = r;
      run.seed = seed0 + r;  // replicas independent; parameter points share seeds (common random numbers)
      run.output = (s.outdir / "runs" / (run.id + ".h5")).string();
      for (auto& [c, v] : p.params)
        if (std::find(s.columns.begin(), s.columns.end(), c) == s.columns.end()) s.columns.push_back(c);
      s.runs.push_back(std::move(run));
    }
  return s;
}

// ---- reading a run's output -----------------------------------------------------------------

// The observables a sweep reduces, from a run's output. An observable the run did not write is
// NaN in the table; one that is not a time series of scalars is an error naming the dataset.
void reduce(const Sweep& s, Run& r) {
  const H5mdFile f(r.output);
  for (const auto& name : s.mean_obs) {
    const auto v = f.scalar_series(name).value_or(std::vector<double>{});
    const std::size_t n = v.size();
    const std::size_t first = n - std::min(n, std::size_t(std::ceil(s.window * double(n))));
    if (n == 0 || first >= n) {
      r.values[name] = r.values[name + "_error"] = std::nan("");
      continue;
    }
    const auto b = block_average(std::span<const double>(v.data() + first, n - first));
    r.values[name] = b.mean;
    r.values[name + "_error"] = b.error;
  }
  for (const auto& name : s.last_obs) {
    const auto v = f.scalar_series(name);
    r.values[name] = v && !v->empty() ? v->back() : std::nan("");
  }
}

// ---- the table ------------------------------------------------------------------------------

std::vector<std::string> value_columns(const Sweep& s) {
  std::vector<std::string> c;
  for (auto& m : s.mean_obs) {
    c.push_back(m);
    c.push_back(m + "_error");
  }
  for (auto& m : s.last_obs) c.push_back(m);
  return c;
}

const Value* param(const Run& r, const std::string& col) {
  for (auto& [c, v] : r.point.params)
    if (c == col) return &v;
  return nullptr;
}

void write_tables(const Sweep& s, const std::vector<const Run*>& rows, const fs::path& stem) {
  const auto vcols = value_columns(s);
  {
    const std::string tmp = stem.string() + ".csv.tmp";
    std::ofstream out(tmp);
    if (!out) throw RunError(tmp + ": cannot create the table");
    out << "run";
    for (auto& c : s.columns) out << "," << c;
    out << ",replica,seed";
    for (auto& c : vcols) out << "," << c;
    out << ",status,seconds,output\n";
    for (const Run* r : rows) {
      out << r->id;
      for (auto& c : s.columns) {
        const Value* v = param(*r, c);
        out << "," << (v ? v->text : "");
      }
      out << "," << r->replica << "," << r->seed;
      for (auto& c : vcols) {
        auto it = r->values.find(c);
        out << "," << (it == r->values.end() ? std::string("nan") : fmt::format("{:.10g}", it->second));
      }
      out << "," << r->status << "," << (std::isnan(r->seconds) ? std::string("nan") : fmt::format("{:.3f}", r->seconds))
          << "," << fs::relative(r->output, s.outdir).string() << "\n";
    }
    out.close();
    fs::rename(tmp, stem.string() + ".csv");
  }
  // HDF5: /sweep/<column>, doubles or fixed-length strings (renamed into place when complete, as the csv)
  H5Table table(stem.string() + ".h5");
  hid_t g = H5Gcreate2(table.id(), "sweep", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t n = rows.size();
  auto strings = [&](const std::string& name, const std::vector<std::string>& v) {
    std::size_t w = 1;
    for (auto& x : v) w = std::max(w, x.size() + 1);
    std::vector<char> buf(w * v.size(), '\0');
    for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].begin(), v[i].end(), buf.begin() + long(i * w));
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, w);
    hid_t sp = H5Screate_simple(1, &n, nullptr);
    hid_t d = H5Dcreate2(g, name.c_str(), t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (n) H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data());
    H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(t);
  };
  {
    std::vector<std::string> ids;
    for (auto* r : rows) ids.push_back(r->id);
    strings("run", ids);
  }
  for (auto& c : s.columns) {
    bool numeric = true;
    for (auto* r : rows)
      if (auto* v = param(*r, c); v && !v->numeric) numeric = false;
    if (numeric) {
      std::vector<double> v;
      for (auto* r : rows) v.push_back(param(*r, c) ? param(*r, c)->number : std::nan(""));
      write_doubles(g, c, v);
    } else {
      std::vector<std::string> v;
      for (auto* r : rows) v.push_back(param(*r, c) ? param(*r, c)->text : "");
      strings(c, v);
    }
  }
  std::vector<double> rep, seed, status, secs;
  std::vector<std::string> outs;
  for (auto* r : rows) {
    rep.push_back(double(r->replica));
    seed.push_back(double(r->seed));
    status.push_back(r->status);
    secs.push_back(r->seconds);
    outs.push_back(fs::relative(r->output, s.outdir).string());
  }
  write_doubles(g, "replica", rep);
  write_doubles(g, "seed", seed);
  for (auto& c : vcols) {
    std::vector<double> v;
    for (auto* r : rows) {
      auto it = r->values.find(c);
      v.push_back(it == r->values.end() ? std::nan("") : it->second);
    }
    write_doubles(g, c, v);
  }
  write_doubles(g, "status", status);
  write_doubles(g, "seconds", secs);
  strings("output", outs);
  H5Gclose(g);
  table.commit();
}

std::string hms(double s) {
  if (!(s >= 0) || std::isinf(s)) return "?";
  const long t = long(s + 0.5);
  if (t >= 3600) return fmt::format("{}h{:02}m", t / 3600, (t / 60) % 60);
  if (t >= 60) return fmt::format("{}m{:02}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}

// wall time of a finished run, kept beside its output (the table of a resumed sweep has it too)
void save_seconds(const Run& r) { std::ofstream(r.output + ".seconds") << fmt::format("{:.6f}\n", r.seconds); }
double load_seconds(const Run& r) {
  std::ifstream in(r.output + ".seconds");
  double s = std::nan("");
  if (in) in >> s;
  return s;
}

// What a run is: the base scene and its overrides. Kept beside the output (<id>.h5.args) so that
// a finished output is reused only for the same run (a changed sweep file re-runs what changed).
std::string run_signature(const Sweep& s, const Run& r) {
  std::string sig = s.scene.string() + "\n";
  for (auto& o : r.point.overrides) sig += o + "\n";
  sig += fmt::format("system.seed={}\n", r.seed);
  return sig;
}
bool same_run(const Sweep& s, const Run& r) {
  std::ifstream in(r.output + ".args");
  if (!in) return false;
  std::stringstream b;
  b << in.rdbuf();
  return b.str() == run_signature(s, r);
}

pid_t spawn(const Sweep& s, const Run& r) {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<std::string> av{exe.string(), "run", s.scene.string()};
  for (auto& o : r.point.overrides) {
    av.push_back("--set");
    av.push_back(o);
  }
  av.push_back("--set");
  av.push_back(fmt::format("system.seed={}", r.seed));
  av.insert(av.end(), {"-o", r.output, "-q", "--overwrite"});
  std::ofstream(r.output + ".args") << run_signature(s, r);
  const std::string log = (fs::path(r.output).replace_extension(".log")).string();
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw RunError("fork failed");
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed sweep takes its runs with it
    if (getppid() != parent) _exit(127);
    FILE* lf = std::fopen(log.c_str(), "w");
    if (lf) {
      dup2(fileno(lf), 1);
      dup2(fileno(lf), 2);
    }
    std::vector<char*> argv;
    for (auto& x : av) argv.push_back(x.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// MPI: started by mpirun (OpenMPI, MPICH/PMI, PMIx) -> MPI_Init, else no MPI at all.
struct Mpi {
  int rank = 0, size = 1;
  bool on = false;
  Mpi() {
#ifdef MODMD_HAVE_MPI
    if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK")) {
      MPI_Init(nullptr, nullptr);
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
      on = true;
    }
#else
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"})
      if (const char* n = std::getenv(v); n && std::atoi(n) > 1) without_mpi = true;
#endif
  }
  bool without_mpi = false;  // started by mpirun with several ranks, but built without MPI
  ~Mpi() {
#ifdef MODMD_HAVE_MPI
    if (on) MPI_Finalize();
#endif
  }
  void abort() {
#ifdef MODMD_HAVE_MPI
    if (on && size > 1) MPI_Abort(MPI_COMM_WORLD, 2);
#endif
  }
};
constexpr int kTagRun = 1, kTagStop = 2, kTagDone = 3;

#ifdef MODMD_HAVE_MPI
int wait_child(pid_t pid) {
  int st = 0;
  while (waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) return 127;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// ranks > 0: run what rank 0 sends, report {index, status, seconds}
int mpi_worker(const Sweep& s) {
  while (true) {
    long idx = 0;
    MPI_Status st;
    MPI_Recv(&idx, 1, MPI_LONG, 0, MPI_ANY_TAG, MPI_COMM_WORLD, &st);
    if (st.MPI_TAG == kTagStop) return 0;
    const Run& r = s.runs.at(std::size_t(idx));
    const auto t0 = std::chrono::steady_clock::now();
    const int status = wait_child(spawn(s, r));
    double msg[3] = {double(idx), double(status),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
    MPI_Send(msg, 3, MPI_DOUBLE, 0, kTagDone, MPI_COMM_WORLD);
  }
}
#endif
}  // namespace

CLI::App* add_sweep_command(CLI::App& app) {
  SweepArgs& a = args;
  auto* c = app.add_subcommand("sweep", "run a parameter sweep of a scene in parallel, resumable (docs/shear-transition.md)");
  c->add_option("sweep", a.file, "sweep file (TOML): scene, [[axis]], replicas, [reduce], [settings.NAME]")->required();
  c->add_option("--setting", a.setting, "use [settings.NAME] of the sweep file (default: its default_setting)");
  c->add_option("-o,--output", a.outdir, "output directory (default: the sweep file's `output`, or its stem)");
  c->add_option("--set", a.overrides, "override a scene key in every run (repeatable)");
  c->add_option("-j,--workers", a.workers, "runs at once (default: the number of cores)");
  c->add_option("--index", a.index, "run only the share I of --of N (runs I, I+N, ...)");
  c->add_option("--of", a.of, "number of shares");
  c->add_flag("--dry-run", a.dry_run, "list the runs and their overrides, run nothing");
  c->add_flag("-q,--quiet", a.quiet, "no progress line");
  return c;
}

int cmd_sweep() {
  const SweepArgs& a = args;
  Mpi mpi;
  try {
    if (mpi.without_mpi)
      throw RunError("started by mpirun with several ranks, but this modmd was built without MPI (install an MPI "
                     "development package, e.g. libopenmpi-dev, and rebuild); use --workers or --index/--of");
    Sweep s = load_sweep(a);
#ifdef MODMD_HAVE_MPI
    if (mpi.on && mpi.rank > 0) {
      if (a.dry_run) return 0;
      return mpi_worker(s);
    }
#endif
    if ((a.index >= 0) != (a.of > 0) || (a.of > 0 && (a.index < 0 || a.index >= a.of)))
      throw RunError("--index I and --of N go together, 0 <= I < N");
    std::vector<Run*> mine;
    for (auto& r : s.runs)
      if (a.of <= 0 || long(r.index % std::size_t(a.of)) == a.index) mine.push_back(&r);
    if (a.dry_run) {
      for (auto* r : mine) {
        std::printf("%s seed=%ld", r->id.c_str(), r->seed);
        for (auto& o : r->point.overrides) std::printf(" --set %s", o.c_str());
        std::printf("\n");
      }
      std::printf("%zu runs (of %zu), base scene %s, output %s\n", mine.size(), s.runs.size(), s.scene.c_str(),
                  s.outdir.c_str());
      return 0;
    }
    fs::create_directories(s.outdir / "runs");
    const fs::path stem = s.outdir / (a.of > 0 ? fmt::format("{}.{}-of-{}", s.stem, a.index, a.of) : s.stem);
    std::ofstream runlog(s.outdir / "runs.log", std::ios::app);
    auto logline = [&](const std::string& l) {
      runlog << l << "\n";
      runlog.flush();
    };

    // finished runs: read, do not repeat
    std::vector<Run*> todo;
    std::size_t resumed = 0;
    for (auto* r : mine) {
      if (h5md_complete(r->output) && same_run(s, *r)) {
        reduce(s, *r);
        r->done = r->resumed = true;
        r->seconds = load_seconds(*r);
        ++resumed;
      } else {
        todo.push_back(r);
      }
    }
    unsigned workers = a.workers ? a.workers : mpi.size > 1 ? 1u : std::max(1u, std::thread::hardware_concurrency());
    std::vector<int> idle_ranks;  // MPI ranks without a run
    for (int k = 1; k < mpi.size; ++k) idle_ranks.push_back(k);
    std::map<int, std::pair<Run*, double>> remote;  // rank -> its run
    if (a.quiet) set_progress_mode(ProgressMode::never);
    ProgressLine line(progress_shown());  // on a terminal (or --progress): one line rewritten in place
    std::fprintf(stderr, "modmd sweep: %zu runs, %zu finished before, %zu to do, %u workers%s; output %s\n",
                 mine.size(), resumed, todo.size(), workers,
                 mpi.size > 1 ? fmt::format(" on rank 0 + {} MPI ranks", mpi.size - 1).c_str() : "", s.outdir.c_str());

    auto write_mine = [&]() {
      std::vector<const Run*> rows;
      for (auto* r : mine)
        if (r->done) rows.push_back(r);
      write_tables(s, rows, stem);
    };
    const auto t0 = std::chrono::steady_clock::now();
    auto now = [&]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
    std::map<pid_t, std::pair<Run*, double>> running;
    std::size_t next = 0, fresh_done = 0, failed = 0, shown = 0;
    double fresh_seconds = 0;
    // The runs done / total and the ETA; without a progress line (not a terminal), a line per
    // finished run, unless -q.
    auto progress = [&]() {
      const std::size_t done = resumed + fresh_done;
      const std::string text = fmt::format("modmd sweep: {}/{} done, {} running, {} failed", done, mine.size(),
                                           running.size() + remote.size(), failed);
      if (line.on()) return line.show(text, todo.empty() ? -1 : double(fresh_done + failed) / double(todo.size()));
      const std::size_t left = mine.size() - done;
      const std::size_t parallel =
          std::min<std::size_t>(workers + std::size_t(mpi.size - 1), std::max<std::size_t>(left, 1));
      const double eta = fresh_done ? fresh_seconds / double(fresh_done) * double(left) / double(parallel) : 0;
      if (!a.quiet)
        std::fprintf(stderr, "%s, elapsed %s, ETA %s\n", text.c_str(), hms(now()).c_str(),
                     fresh_done ? hms(eta).c_str() : "?");
    };
    auto finish = [&](Run* r, int status, double seconds) {
      r->seconds = seconds;
      r->status = status;
      if (r->status == 0 && h5md_complete(r->output)) {
        save_seconds(*r);
        reduce(s, *r);
        r->done = true;
        ++fresh_done;
        fresh_seconds += r->seconds;
        logline(fmt::format("done {} {:.3f}", r->id, r->seconds));
      } else {
        ++failed;
        logline(fmt::format("failed {} status {}", r->id, r->status));
        line.end();
        std::fprintf(stderr, "modmd sweep: run %s failed (exit status %d): see %s\n", r->id.c_str(), r->status,
                     fs::path(r->output).replace_extension(".log").c_str());
        r->done = true;  // in the table with its status, reductions NaN
      }
      write_mine();
    };
    while (next < todo.size() || !running.empty() || !remote.empty()) {
      while (next < todo.size() && running.size() < workers) {
        Run* r = todo[next++];
        logline(fmt::format("start {} {}", r->id, r->output));
        running[spawn(s, *r)] = {r, now()};
      }
#ifdef MODMD_HAVE_MPI
      while (next < todo.size() && !idle_ranks.empty()) {
        Run* r = todo[next++];
        const int k = idle_ranks.back();
        idle_ranks.pop_back();
        logline(fmt::format("start {} {} rank {}", r->id, r->output, k));
        long idx = long(r->index);
        MPI_Send(&idx, 1, MPI_LONG, k, kTagRun, MPI_COMM_WORLD);
        remote[k] = {r, now()};
      }
#endif
      if (fresh_done + failed > 0 && fresh_done + failed != shown) {
        progress();
        shown = fresh_done + failed;
      }
      if (mpi.size == 1) {  // block on the children
        int st = 0;
        const pid_t pid = waitpid(-1, &st, 0);
        if (pid < 0) {
          if (errno == EINTR) continue;
          throw RunError("waitpid failed");
        }
        auto it = running.find(pid);
        if (it == running.end()) continue;
        Run* r = it->second.first;
        const double t = now() - it->second.second;
        running.erase(it);
        finish(r, WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), t);
        continue;
      }
#ifdef MODMD_HAVE_MPI
      // poll children and ranks
      bool any = false;
      int st = 0;
      const pid_t pid = running.empty() ? 0 : waitpid(-1, &st, WNOHANG);
      if (pid > 0) {
        any = true;
        auto it = running.find(pid);
        if (it != running.end()) {
          Run* r = it->second.first;
          const double t = now() - it->second.second;
          running.erase(it);
          finish(r, WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st), t);
        }
      }
      int flag = 0;
      MPI_Status ms;
      MPI_Iprobe(MPI_ANY_SOURCE, kTagDone, MPI_COMM_WORLD, &flag, &ms);
      if (flag) {
        any = true;
        double msg[3];
        MPI_Recv(msg, 3, MPI_DOUBLE, ms.MPI_SOURCE, kTagDone, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        auto it = remote.find(ms.MPI_SOURCE);
        if (it != remote.end()) {
          Run* r = it->second.first;
          remote.erase(it);
          idle_ranks.push_back(ms.MPI_SOURCE);
          finish(r, int(msg[1]), msg[2]);
        }
      }
      if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(20));
#endif
    }
#ifdef MODMD_HAVE_MPI
    for (int k = 1; k < mpi.size; ++k) {
      long stop = -1;
      MPI_Send(&stop, 1, MPI_LONG, k, kTagStop, MPI_COMM_WORLD);
    }
#endif
    write_mine();
    if (line.on()) progress();  // the line's final state: every run done
    line.end();
    std::printf("modmd sweep: %zu runs (%zu run now, %zu resumed, %zu failed) in %.1f s; table %s.csv and %s.h5\n",
                mine.size(), fresh_done + failed, resumed, failed, now(), stem.c_str(), stem.c_str());
    return failed ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd sweep: error: %s\n", e.what());
    mpi.abort();
    return 2;
  }
}

}  // namespace modmd::app
