// modmd compare integrators SCENE: the work-precision benchmark.
//
// Runs every integrator x dt from the scene's initial state to time T and measures, per run:
// wall time of the step loop (median of --repeat runs), force evaluations, the position error at
// T against a reference (RMS over particles, minimum image, matched by particle id), the maximum
// relative energy error |E(t) - E(0)| / |E(0)| over the run and the energy drift rate (least-
// squares slope of (E(t) - E(0)) / |E(0)| against t, per unit time). The reference is the exact
// solution when the scene is a harmonic trap or a Kepler field alone (one force, no thermostat,
// a non-periodic box; bound orbits for Kepler) and otherwise gsl-ode (rk8pd) at tolerance 1e-12,
// whose own error is estimated by a second run at tolerance 1e-10.
//
// --stability grows dt geometrically from the first --dt value until a run of --stability-steps
// steps blows up: a non-finite value, or a relative energy error above --threshold (its default
// is far above the bounded error of a stable symplectic method near its limit, and reached
// within a few hundred steps by the exponential growth past it). dt_max is the last dt that did
// not blow up; on a harmonic trap the linear stability limit omega dt_max of the integrator's
// one-step map, measured from one-step runs, is printed beside it.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include <modmd/error.hpp>
#include <modmd/progress.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

namespace modmd::app {
namespace {
namespace fs = std::filesystem;

struct CompareArgs {
  std::string scene;
  std::vector<std::string> integrators;
  std::vector<double> dts;
  double time = 0;
  std::string reference = "auto";
  int repeat = 3;
  std::string csv, plot;
  bool stability = false;
  double growth = 1.05;
  double threshold = 1e6;
  std::uint64_t stability_steps = 2000;
  double ref_tol = 1e-12;
  std::uint64_t equilibrate = 0;
  std::vector<std::string> overrides;
} args;

const std::vector<std::string> default_integrators = {"euler",    "symplectic-euler", "velocity-verlet",
                                                      "leapfrog", "rk4",              "yoshida4",
                                                      "forest-ruth", "omelyan4"};

// ---- scenes -------------------------------------------------------------------------------------
struct Base {
  toml::table tbl;
  fs::path path;
};

// The scene with the given integrator, steps and a thermo analyzer; no output file, no other
// analyzers (the comparison times the integrator, not the analysis).
Scene make_scene(const Base& b, const std::string& integrator, double dt, std::uint64_t steps,
                 std::uint64_t every, const toml::table& extra = {}) {
  toml::table t = b.tbl;
  t.erase("output");
  t.erase("analyzer");
  toml::table integ{{"plugin", integrator}, {"dt", dt}};
  for (auto&& [k, v] : extra) integ.insert_or_assign(k, v);
  t.insert_or_assign("integrator", std::move(integ));
  toml::table run;
  run.insert_or_assign("steps", static_cast<std::int64_t>(steps));
  // the comparison tells blow-ups itself (a non-finite value, or an energy error above
  // --threshold): the divergence guard is off
  run.insert_or_assign("max_temperature", std::numeric_limits<double>::infinity());
  t.insert_or_assign("run", std::move(run));
  toml::array an;
  an.push_back(toml::table{{"plugin", "thermo"}, {"every", static_cast<std::int64_t>(every)}});
  t.insert_or_assign("analyzer", std::move(an));
  std::ostringstream os;
  os << t;
  return load_scene_text(os.str(), b.path.string(), args.overrides, "");
}

// ---- one run ------------------------------------------------------------------------------------
struct Outcome {
  bool ok = true;
  std::string why;
  std::uint64_t steps = 0, evals = 0;
  double wall = 0;
  std::vector<double> x;  // final positions in id order, D per particle
  std::vector<double> t, e;
  double energy_error = 0, drift = 0;
};

template <int D>
Outcome run_one(const Scene& sc) {
  Outcome o;
  Simulation<D> sim(sc);
  sim.initialize();
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t, double time, double v) {
    if (name == "total_energy") {
      o.t.push_back(time);
      o.e.push_back(v);
    }
  };
  try {
    const RunSummary s = sim.run(opts);
    o.steps = s.steps;
    o.evals = s.force_evaluations;
    o.wall = s.seconds;
  } catch (const RunError& e) {
    o.ok = false;
    o.why = e.what();
    return o;
  }
  auto& P = sim.particles();
  std::vector<std::size_t> ord(P.size());
  std::iota(ord.begin(), ord.end(), std::size_t{0});
  std::sort(ord.begin(), ord.end(), [&](auto a, auto b) { return P.id[a] < P.id[b]; });
  for (auto i : ord)
    for (int k = 0; k < D; ++k) o.x.push_back(P.x[i][k]);
  if (!o.e.empty()) {
    const double e0 = o.e.front(), s0 = std::max(std::fabs(e0), 1e-300);
    double mt = 0, me = 0;
    const double n = static_cast<double>(o.e.size());
    for (std::size_t i = 0; i < o.e.size(); ++i) {
      const double r = (o.e[i] - e0) / s0;
      if (!std::isfinite(r)) o.energy_error = std::numeric_limits<double>::infinity();
      else o.energy_error = std::max(o.energy_error, std::fabs(r));
      mt += o.t[i] / n;
      me += r / n;
    }
    double stt = 0, ste = 0;
    for (std::size_t i = 0; i < o.e.size(); ++i) {
      stt += (o.t[i] - mt) * (o.t[i] - mt);
      ste += (o.t[i] - mt) * ((o.e[i] - e0) / s0 - me);
    }
    o.drift = stt > 0 ? ste / stt : 0.0;
  }
  for (double v : o.x)
    if (!std::isfinite(v)) {
      o.ok = false;
      o.why = "non-finite positions";
    }
  return o;
}

Outcome run_scene_any(const Scene& sc) {
  return with_dimension(sc, [&](auto d) { return run_one<d()>(sc); });
}

// ---- the initial state and the exact references ------------------------------------------------
struct Initial {
  int dim = 3;
  std::vector<double> x, v, inv_mass, lengths;
  std::vector<bool> periodic;
  std::string exact;  // "harmonic-trap", "kepler" or ""
  double k = 0, gm = 0;
  std::vector<double> center;
};

template <int D>
Initial initial_state(const Scene& sc) {
  Simulation<D> sim(sc);
  sim.initialize();
  Initial in;
  in.dim = D;
  auto& P = sim.particles();
  std::vector<std::size_t> ord(P.size());
  std::iota(ord.begin(), ord.end(), std::size_t{0});
  std::sort(ord.begin(), ord.end(), [&](auto a, auto b) { return P.id[a] < P.id[b]; });
  for (auto i : ord) {
    for (int k = 0; k < D; ++k) {
      in.x.push_back(P.x[i][k]);
      in.v.push_back(P.v[i][k]);
    }
    in.inv_mass.push_back(P.inv_mass[i]);
  }
  bool any_periodic = false;
  for (int k = 0; k < D; ++k) {
    in.lengths.push_back(sim.box().length(k));
    in.periodic.push_back(sim.box().periodic(k));
    any_periodic |= sim.box().periodic(k);
  }
  const auto forces = sc.all(Kind::Force);
  if (forces.size() == 1 && !sc.find(Kind::Thermostat) && !any_periodic) {
    const auto& spec = *forces[0];
    const std::string name = spec.plugin->manifest->name;
    if (name == "harmonic-trap" || name == "kepler") {
      in.exact = name;
      if (name == "harmonic-trap") in.k = spec.params.number("k");
      else in.gm = spec.params.number("gm");
      if (spec.params.has("center")) in.center = spec.params.numbers("center");
      else
        for (int k = 0; k < D; ++k) in.center.push_back(0.5 * sim.box().length(k));
    }
  }
  return in;
}

// Kepler two-body propagation by Lagrange's f and g functions for a bound orbit (Danby,
// Fundamentals of Celestial Mechanics, sec. 6.8). Returns false for an unbound orbit.
bool kepler_propagate(double mu, const double r0v[3], const double v0v[3], double t, double out[3]) {
  const double r0 = std::sqrt(r0v[0] * r0v[0] + r0v[1] * r0v[1] + r0v[2] * r0v[2]);
  const double v2 = v0v[0] * v0v[0] + v0v[1] * v0v[1] + v0v[2] * v0v[2];
  const double a = 1.0 / (2.0 / r0 - v2 / mu);
  if (!(a > 0)) return false;
  const double n = std::sqrt(mu / (a * a * a));
  const double rv = r0v[0] * v0v[0] + r0v[1] * v0v[1] + r0v[2] * v0v[2];
  const double ec = 1.0 - r0 / a, es = rv / std::sqrt(mu * a);  // e cos E0, e sin E0
  const double M = n * t;
  double dE = M;  // solve M = dE - ec sin dE + es (1 - cos dE)
  for (int it = 0; it < 100; ++it) {
    const double F = dE - ec * std::sin(dE) + es * (1.0 - std::cos(dE)) - M;
    const double Fp = 1.0 - ec * std::cos(dE) + es * std::sin(dE);
    const double step = F / Fp;
    dE -= step;
    if (std::fabs(step) < 1e-16 * std::max(1.0, std::fabs(dE))) break;
  }
  const double f = 1.0 - a / r0 * (1.0 - std::cos(dE));
  const double g = t - (dE - std::sin(dE)) / n;
  for (int k = 0; k < 3; ++k) out[k] = f * r0v[k] + g * v0v[k];
  return true;
}

// Exact positions at time T (id order), or nullopt when the scene has no exact solution.
std::optional<std::vector<double>> exact_positions(const Initial& in, double T) {
  if (in.exact.empty()) return std::nullopt;
  const std::size_t D = static_cast<std::size_t>(in.dim), n = in.inv_mass.size();
  std::vector<double> x(n * D);
  for (std::size_t i = 0; i < n; ++i) {
    if (in.exact == "harmonic-trap") {
      const double w = std::sqrt(in.k * in.inv_mass[i]);
      for (std::size_t k = 0; k < D; ++k) {
        const double d = in.x[i * D + k] - in.center[k], v = in.v[i * D + k];
        x[i * D + k] = in.center[k] + d * std::cos(w * T) + (w > 0 ? v / w * std::sin(w * T) : v * T);
      }
    } else {
      if (in.inv_mass[i] == 0.0) {
        for (std::size_t k = 0; k < D; ++k) x[i * D + k] = in.x[i * D + k];
        continue;
      }
      double r[3] = {0, 0, 0}, v[3] = {0, 0, 0}, o[3];
      for (std::size_t k = 0; k < D; ++k) r[k] = in.x[i * D + k] - in.center[k], v[k] = in.v[i * D + k];
      if (!kepler_propagate(in.gm, r, v, T, o)) return std::nullopt;
      for (std::size_t k = 0; k < D; ++k) x[i * D + k] = in.center[k] + o[k];
    }
  }
  return x;
}

double rms_distance(const Initial& in, const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t D = static_cast<std::size_t>(in.dim), n = a.size() / D;
  double s = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < D; ++k) {
      double d = a[i * D + k] - b[i * D + k];
      if (in.periodic[k]) d -= in.lengths[k] * std::round(d / in.lengths[k]);
      s += d * d;
    }
  return std::sqrt(s / static_cast<double>(n));
}

// ---- the linear stability limit on the harmonic oscillator, measured ----------------------------
// On x'' = -omega^2 x one step of an integrator is a linear map of (x, v) whose matrix depends on
// z = omega dt only; its columns are the states after one step from (1, 0) and from (0, 1). The
// integrator is stable at z when no eigenvalue of the map has a modulus above 1. One run measures
// a whole grid of z: particles of mass 1/z^2 in a harmonic trap of k = 1, stepped once with
// dt = 1, in pairs started at (1, 0) and (0, 1).
struct Limit {
  bool unconditional = false;  // unstable at the smallest z of the grid: no stable step
  std::optional<double> z;     // the smallest unstable z; none: stable over the whole grid
};

constexpr double trap_center = 2.0;  // of a small box, so positions keep their precision near it

std::string map_scene(const std::string& integrator, const std::vector<double>& z) {
  toml::array x, v, m;
  for (double zi : z)
    for (int start = 0; start < 2; ++start) {
      x.push_back(trap_center + (start == 0 ? 1.0 : 0.0));
      x.push_back(trap_center);
      v.push_back(start == 1 ? 1.0 : 0.0);
      v.push_back(0.0);
      m.push_back(1.0 / (zi * zi));
    }
  const toml::table t{
      {"system", toml::table{{"dimension", 2}}},
      {"box", toml::table{{"lengths", toml::array{2 * trap_center, 2 * trap_center}}, {"periodic", false}}},
      {"init", toml::array{toml::table{{"plugin", "particles"}, {"positions", x}, {"velocities", v}, {"masses", m}}}},
      {"force", toml::array{toml::table{{"plugin", "harmonic-trap"},
                                        {"k", 1.0},
                                        {"center", toml::array{trap_center, trap_center}}}}},
      {"integrator", toml::table{{"plugin", integrator}, {"dt", 1.0}}},
      {"output", toml::table{{"file", ""}}},
      {"run", toml::table{{"steps", 1}, {"max_temperature", std::numeric_limits<double>::infinity()}}}};
  std::ostringstream os;
  os << t;
  return os.str();
}

// Whether the integrator's one-step map is unstable, for every z.
std::vector<bool> unstable(const std::string& integrator, const std::vector<double>& z) {
  const Scene sc = load_scene_text(map_scene(integrator, z), "oscillator map", {}, "");
  Simulation<2> sim(sc);
  sim.initialize();
  sim.run();
  const auto& P = sim.particles();
  std::vector<std::size_t> at(P.size());  // the particles in id order: the order they were listed
  std::iota(at.begin(), at.end(), std::size_t{0});
  std::sort(at.begin(), at.end(), [&](auto a, auto b) { return P.id[a] < P.id[b]; });
  std::vector<bool> out(z.size());
  for (std::size_t k = 0; k < z.size(); ++k) {
    const std::size_t a = at[2 * k], b = at[2 * k + 1];
    const double xa = P.x[a][0] - trap_center, va = P.v[a][0], xb = P.x[b][0] - trap_center, vb = P.v[b][0];
    const double half_trace = 0.5 * (xa + vb), det = xa * vb - xb * va, disc = half_trace * half_trace - det;
    const double modulus = disc < 0 ? std::sqrt(det) : std::fabs(half_trace) + std::sqrt(disc);
    out[k] = !(modulus <= 1.0 + 1e-9);  // rounding of a symplectic map's det = 1 stays far below
  }
  return out;
}

// The first unstable z on a grid from 1e-3 to 10, then refined twice in the cell where it lies.
Limit stability_limit(const std::string& integrator) {
  constexpr std::size_t points = 10000;
  double lo = 0.0, hi = 10.0;
  Limit limit;
  for (int level = 0; level < 3; ++level) {
    std::vector<double> z(points);
    for (std::size_t i = 0; i < points; ++i) z[i] = lo + (hi - lo) * static_cast<double>(i + 1) / points;
    const auto u = unstable(integrator, z);
    const auto first = std::find(u.begin(), u.end(), true);
    if (first == u.end()) return limit;
    const auto k = static_cast<std::size_t>(first - u.begin());
    if (level == 0 && k == 0) return Limit{true, z[0]};
    limit.z = z[k];
    hi = z[k];
    lo = k ? z[k - 1] : lo;
  }
  return limit;
}

// ---- plotting -----------------------------------------------------------------------------------
const char* plot_script = R"PY(
import csv, math, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
src, out, title = sys.argv[1], sys.argv[2], sys.argv[3]
rows = list(csv.DictReader(open(src)))
names = []
for r in rows:
    if r["integrator"] not in names: names.append(r["integrator"])
fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
for name in names:
    rs = [r for r in rows if r["integrator"] == name and math.isfinite(float(r["pos_error"])) and float(r["pos_error"]) > 0]
    if not rs: continue
    w = [float(r["wall_s"]) for r in rs]; e = [float(r["pos_error"]) for r in rs]; d = [float(r["dt"]) for r in rs]
    a1.loglog(w, e, "o-", label=name, ms=4)
    ok = [(x, y) for x, y in zip(d, e) if y > 1e-12]
    lab = name
    if len(ok) >= 2:
        lx = [math.log(x) for x, _ in ok]; ly = [math.log(y) for _, y in ok]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        sl = sum((p - mx) * (q - my) for p, q in zip(lx, ly)) / sum((p - mx) ** 2 for p in lx)
        lab = "%s (order %.2f)" % (name, sl)
    a2.loglog(d, e, "o-", label=lab, ms=4)
a1.set_xlabel("wall time of the run [s]"); a1.set_ylabel("position error at T (RMS)")
a1.set_title("work-precision"); a1.grid(True, which="both", alpha=0.3); a1.legend(fontsize=7)
a2.set_xlabel("dt"); a2.set_ylabel("position error at T (RMS)")
a2.set_title("error vs dt (fitted slope = observed order)"); a2.grid(True, which="both", alpha=0.3)
a2.legend(fontsize=7)
fig.suptitle(title, fontsize=10)
fig.tight_layout()
fig.savefig(out, dpi=80)
)PY";

int make_plot(const std::string& csv, const std::string& png, const std::string& title) {
  const fs::path script = fs::temp_directory_path() / fmt::format("modmd-plot-{}.py", getpid());
  {
    std::ofstream f(script);
    f << plot_script;
  }
  const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' '{}' '{}'", script.string(), csv, png, title);
  const int rc = std::system(cmd.c_str());
  fs::remove(script);
  return rc;
}

// ---- the command --------------------------------------------------------------------------------
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::uint64_t steps_for(double T, double dt) {
  const double n = T / dt;
  const double r = std::round(n);
  if (r < 1 || std::fabs(n - r) > 1e-6 * r)
    throw std::invalid_argument(fmt::format("T = {} is not a whole number of steps of dt = {}", T, dt));
  return static_cast<std::uint64_t>(r);
}

int run_compare() {
  const auto& A = args;
  Base base;
  base.path = A.scene;
  try {
    base.tbl = toml::parse(read_scene_file(A.scene), A.scene);
  } catch (const toml::parse_error& e) {
    std::fprintf(stderr, "modmd: %s: %s\n", A.scene.c_str(), e.what());
    return 2;
  } catch (const SceneError& e) {  // not a regular file, too long
    std::fprintf(stderr, "modmd: %s", e.what());
    return 2;
  }
  // The scene's own integrator and run length give the defaults.
  double scene_dt = 0;
  std::uint64_t scene_steps = 0;
  if (auto* t = base.tbl["integrator"]["dt"].as_floating_point()) scene_dt = t->get();
  if (auto* s = base.tbl["run"]["steps"].as_integer()) scene_steps = static_cast<std::uint64_t>(s->get());
  std::vector<double> dts = A.dts;
  if (dts.empty()) {
    if (scene_dt <= 0) {
      std::fprintf(stderr, "modmd: the scene has no [integrator] dt: give --dt\n");
      return 2;
    }
    dts = {scene_dt, scene_dt / 2, scene_dt / 4, scene_dt / 8};
  }
  double T = A.time > 0 ? A.time : scene_dt * static_cast<double>(scene_steps);
  if (!(T > 0) && !A.stability) {
    std::fprintf(stderr, "modmd: give --time (the scene has no [run] steps x dt)\n");
    return 2;
  }
  const auto names = A.integrators.empty() ? default_integrators : A.integrators;

  try {
    // --equilibrate N: run the scene as given for N steps, then start every run from its last
    // state (a temporary H5MD file read back with the from-file initializer).
    std::string equilibrated;
    if (A.equilibrate > 0) {
      equilibrated = (fs::temp_directory_path() / fmt::format("modmd-equilibrated-{}.h5", getpid())).string();
      toml::table t = base.tbl;
      t.erase("analyzer");
      t.insert_or_assign("output", toml::table{{"file", equilibrated},
                                               {"trajectory_every", static_cast<std::int64_t>(A.equilibrate)}});
      t.insert_or_assign("run", toml::table{{"steps", static_cast<std::int64_t>(A.equilibrate)}});
      std::ostringstream os;
      os << t;
      const RunSummary s = run_scene(load_scene_text(os.str(), base.path.string(), A.overrides, ""));
      std::printf("# equilibrated: %llu steps with the scene's integrator (%.3g s)\n", (unsigned long long)s.steps,
                  s.seconds);
      toml::array init;
      init.push_back(toml::table{{"plugin", "from-file"}, {"path", equilibrated}, {"frame", -1}});
      base.tbl.insert_or_assign("init", std::move(init));
      // --set init.* changed the initializers that ran: they are replaced by from-file now
      std::erase_if(args.overrides, [](const std::string& o) { return o.rfind("init.", 0) == 0; });
    }
    struct Cleanup {
      std::string f;
      ~Cleanup() {
        if (!f.empty()) fs::remove(f);
      }
    } cleanup{equilibrated};
    const Scene probe = make_scene(base, "velocity-verlet", dts.front(), 0, 1);
    const Initial init = with_dimension(probe, [&](auto d) { return initial_state<d()>(probe); });
    const std::size_t D = static_cast<std::size_t>(init.dim);

    if (A.stability) {
      double omega = 0;
      if (init.exact == "harmonic-trap")
        for (double im : init.inv_mass) omega = std::max(omega, std::sqrt(init.k * im));
      std::printf("# stability: dt grown by %.3g from %.4g until a run of %llu steps has a non-finite value or a "
                  "relative energy error > %.3g\n",
                  A.growth, dts.front(), (unsigned long long)A.stability_steps, A.threshold);
      std::printf("%-18s %12s %12s %14s %12s  %s\n", "integrator", "dt_max", "omega*dt_max", "theory", "dt_fail",
                  "reason");
      for (const auto& name : names) {
        if (name == "gsl-ode") {  // adaptive: it shrinks its internal steps, it does not blow up
          std::printf("%-18s %12s %12s %14s %12s  %s\n", name.c_str(), "-", "-", "-", "-", "adaptive: no limit");
          continue;
        }
        double dt = dts.front(), last_ok = 0;
        std::string reason = "not reached";
        for (int it = 0; it < 400; ++it) {
          const std::uint64_t every = std::max<std::uint64_t>(1, A.stability_steps / 200);
          const Outcome o = run_scene_any(make_scene(base, name, dt, A.stability_steps, every));
          if (!o.ok || !(o.energy_error <= A.threshold)) {
            reason = !o.ok ? "non-finite" : fmt::format("energy error {:.3g}", o.energy_error);
            break;
          }
          last_ok = dt;
          dt *= A.growth;
        }
        std::string theory = "-";
        if (omega > 0) {
          const Limit lim = stability_limit(name);
          if (lim.unconditional) theory = "none";
          else if (lim.z) theory = fmt::format("{:.4f}", *lim.z);
        }
        std::printf("%-18s %12.6g %12s %14s %12.6g  %s\n", name.c_str(), last_ok,
                    omega > 0 ? fmt::format("{:.4f}", omega * last_ok).c_str() : "-", theory.c_str(), dt,
                    reason.c_str());
        std::fflush(stdout);
      }
      return 0;
    }

    // The reference.
    std::vector<double> ref;
    std::string ref_desc;
    std::string refname = A.reference;
    if (refname == "auto" || refname == "exact") {
      if (auto ex = exact_positions(init, T)) {
        ref = *ex;
        ref_desc = "exact (" + init.exact + ")";
      } else if (refname == "exact") {
        std::fprintf(stderr, "modmd: no exact solution for this scene (one harmonic-trap or kepler force, no "
                             "thermostat, non-periodic box)\n");
        return 2;
      }
    }
    if (ref.empty()) {
      if (refname == "auto" || refname == "exact") refname = "gsl-ode";
      const std::uint64_t nref = 200;
      const double dref = T / static_cast<double>(nref);
      auto reference_run = [&](double tol) {
        toml::table extra;
        if (refname == "gsl-ode") {
          extra.insert_or_assign("abs_tol", tol);
          extra.insert_or_assign("rel_tol", tol);
        }
        const auto t0 = std::chrono::steady_clock::now();
        Outcome o = run_scene_any(make_scene(base, refname, refname == "gsl-ode" ? dref : dts.back(),
                                             refname == "gsl-ode" ? nref : steps_for(T, dts.back()), 1, extra));
        o.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (!o.ok) throw std::runtime_error("the reference run failed: " + o.why);
        return o;
      };
      const Outcome r1 = reference_run(A.ref_tol);
      ref = r1.x;
      ref_desc = refname == "gsl-ode" ? fmt::format("gsl-ode rk8pd, tolerance {:.0e}", A.ref_tol) : refname;
      ref_desc += fmt::format(" ({} force evaluations, {:.3g} s, energy error {:.3e})", r1.evals, r1.wall,
                              r1.energy_error);
      if (refname == "gsl-ode") {
        const Outcome r2 = reference_run(A.ref_tol * 100);
        ref_desc += fmt::format("; its error estimate (distance to the run at tolerance {:.0e}): {:.3e}",
                                A.ref_tol * 100, rms_distance(init, r1.x, r2.x));
      }
    }
    std::printf("# scene %s, %zu particles, D = %zu, T = %.6g\n# reference: %s\n", A.scene.c_str(),
                init.inv_mass.size(), D, T, ref_desc.c_str());

    std::string csv_path = A.csv;
    bool tmp_csv = false;
    if (csv_path.empty() && !A.plot.empty()) {
      csv_path = (fs::temp_directory_path() / fmt::format("modmd-compare-{}.csv", getpid())).string();
      tmp_csv = true;
    }
    std::FILE* csv = nullptr;
    if (!csv_path.empty()) {
      csv = std::fopen(csv_path.c_str(), "w");
      if (!csv) {
        std::fprintf(stderr, "modmd: cannot write %s\n", csv_path.c_str());
        return 1;
      }
      std::fprintf(csv, "integrator,dt,steps,force_evals,wall_s,pos_error,energy_error,drift_rate\n");
    }
    std::printf("%-18s %10s %9s %11s %10s %12s %12s %12s\n", "integrator", "dt", "steps", "force_evals", "wall_s",
                "pos_error", "energy_error", "drift_rate");
    std::map<std::string, std::vector<std::pair<double, double>>> errs;
    ProgressLine progress(progress_shown());
    const std::size_t runs = names.size() * dts.size() * static_cast<std::size_t>(std::max(1, A.repeat));
    std::size_t started = 0;
    for (const auto& name : names) {
      for (double dt : dts) {
        const std::uint64_t n = steps_for(T, dt);
        const std::uint64_t every = std::max<std::uint64_t>(1, n / 100);
        const Scene sc = make_scene(base, name, dt, n, every);
        Outcome first;
        std::vector<double> walls;
        for (int r = 0; r < std::max(1, A.repeat); ++r) {
          if (progress.due())
            progress.show(fmt::format("modmd compare: run {}/{} ({}, dt = {:g})", started + 1, runs, name, dt),
                          double(started) / double(runs));
          ++started;
          Outcome o = run_scene_any(sc);
          walls.push_back(o.wall);
          if (r == 0) first = std::move(o);
          if (!first.ok) break;
        }
        const double perr =
            first.ok ? rms_distance(init, first.x, ref) : std::numeric_limits<double>::quiet_NaN();
        const double wall = median(walls);
        if (first.ok) errs[name].emplace_back(dt, perr);
        progress.clear();
        std::printf("%-18s %10.4g %9llu %11llu %10.4g %12.4e %12.4e %12.4e%s\n", name.c_str(), dt,
                    (unsigned long long)n, (unsigned long long)first.evals, wall, perr,
                    first.ok ? first.energy_error : std::numeric_limits<double>::infinity(), first.drift,
                    first.ok ? "" : ("  (" + first.why + ")").c_str());
        std::fflush(stdout);
        if (csv)
          std::fprintf(csv, "%s,%.17g,%llu,%llu,%.6g,%.10g,%.10g,%.10g\n", name.c_str(), dt, (unsigned long long)n,
                       (unsigned long long)first.evals, wall, perr,
                       first.ok ? first.energy_error : std::numeric_limits<double>::infinity(), first.drift);
      }
    }
    progress.clear();
    if (csv) std::fclose(csv);
    // Observed orders: least-squares slope of log error vs log dt (errors above 1e-12 only: below,
    // round-off and the reference's own error dominate).
    std::printf("# observed order (slope of log pos_error vs log dt)\n");
    for (const auto& name : names) {
      std::vector<double> lx, ly;
      for (auto [dt, e] : errs[name])
        if (e > 1e-12 && std::isfinite(e)) lx.push_back(std::log(dt)), ly.push_back(std::log(e));
      if (lx.size() < 2) {
        std::printf("order %-18s -\n", name.c_str());
        continue;
      }
      const double mx = std::accumulate(lx.begin(), lx.end(), 0.0) / double(lx.size());
      const double my = std::accumulate(ly.begin(), ly.end(), 0.0) / double(ly.size());
      double sxx = 0, sxy = 0;
      for (std::size_t i = 0; i < lx.size(); ++i) sxx += (lx[i] - mx) * (lx[i] - mx), sxy += (lx[i] - mx) * (ly[i] - my);
      std::printf("order %-18s %.3f\n", name.c_str(), sxy / sxx);
    }
    if (!A.plot.empty()) {
      const int rc = make_plot(csv_path, A.plot,
                               fmt::format("{} (N = {}, T = {:g}; reference: {})", fs::path(A.scene).filename().string(),
                                           init.inv_mass.size(), T, ref_desc.substr(0, ref_desc.find(" ("))));
      if (tmp_csv) fs::remove(csv_path);
      if (rc != 0) {
        std::fprintf(stderr, "modmd: plotting failed (needs /usr/bin/python3 with matplotlib)\n");
        return 1;
      }
      std::printf("# plot: %s\n", A.plot.c_str());
    }
    return 0;
  } catch (const SceneError& e) {
    for (const auto& d : e.diagnostics) std::fprintf(stderr, "%s: error: %s\n", d.where.c_str(), d.message.c_str());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "modmd: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    return 1;
  }
}
}  // namespace

// `modmd compare integrators ...`; registered by main.cpp.
CLI::App* add_compare_command(CLI::App& app) {
  auto* cmp = app.add_subcommand("compare", "benchmarks");
  cmp->require_subcommand(1);
  auto* c = cmp->add_subcommand("integrators", "work-precision comparison of integrators on a scene");
  c->add_option("scene", args.scene, "scene file (TOML)")->required();
  c->add_option("--integrators", args.integrators, "comma-separated integrator plugins")->delimiter(',');
  c->add_option("--dt", args.dts, "comma-separated time steps (default: the scene's dt x 1, 1/2, 1/4, 1/8)")
      ->delimiter(',');
  c->add_option("--time", args.time, "run length T (default: the scene's steps x dt)");
  c->add_option("--reference", args.reference,
                "auto (exact if known, else gsl-ode), exact, gsl-ode, or an integrator at the smallest dt")
      ->capture_default_str();
  c->add_option("--reference-tol", args.ref_tol, "gsl-ode tolerance of the reference")->capture_default_str();
  c->add_option("--repeat", args.repeat, "runs per point; wall time is the median")->capture_default_str();
  c->add_option("--csv", args.csv, "write the table as CSV");
  c->add_option("--plot", args.plot, "write the work-precision PNG (needs python3-matplotlib)");
  c->add_flag("--stability", args.stability, "find the largest stable dt of each integrator");
  c->add_option("--growth", args.growth, "stability: dt growth factor")->capture_default_str();
  c->add_option("--threshold", args.threshold, "stability: relative energy error counted as blow-up")->capture_default_str();
  c->add_option("--stability-steps", args.stability_steps, "stability: steps per trial run")->capture_default_str();
  c->add_option("--equilibrate", args.equilibrate,
                "first run the scene as given for this many steps and start every run from its last state");
  c->add_option("--set", args.overrides, "override a scene key: section.key=value");
  return cmp;
}
int run_compare_command() { return run_compare(); }

}  // namespace modmd::app
