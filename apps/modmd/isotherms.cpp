// `modmd isotherms`: for every temperature and density, run the scene (thermostatted NVT),
// discard the equilibration, and collect <p> +- err and <u> +- err (block averages,
// Flyvbjerg-Petersen) into one table: CSV and HDF5, and a plot p(rho) for each T with the
// critical isotherm p - p_c = A |rho - rho_c|^delta sgn(rho - rho_c) overlaid (delta = 4.8,
// rho_c = 0.3, p_c = 0.11 as in the thesis, ch. 5 (docs/lj.md); A fitted to the isotherm closest to
// that form). The state point is set through scene keys (--density-key, --temperature-key).
#include <fmt/format.h>
#include <hdf5.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <modmd/error.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

#include "h5_table.hpp"

#include <CLI/CLI.hpp>

namespace modmd::app {

namespace {
struct IsothermArgs {
  std::string scene;
  std::vector<std::string> overrides;
  std::string temperatures = "1.05,1.1,1.15,1.2";
  std::string densities = "0.1,0.2,0.3,0.4,0.5,0.6";
  std::string density_key = "init.0.density";
  std::vector<std::string> temperature_keys = {"init.1.temperature", "thermostat.temperature"};
  std::uint64_t equilibrate = 10000;
  std::string table = "isotherms";
  std::string plot;
  double rho_c = 0.3, p_c = 0.11, delta = 4.8;
} args;

struct Row {
  double T, rho, p, p_err, u, u_err, T_meas, T_err;
  double seconds;
};

void write_h5(const std::string& file, const std::vector<Row>& rows) {
  H5Table table(file);
  hid_t g = H5Gcreate2(table.id(), "isotherms", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  auto column = [&](const char* name, double Row::*m) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(r.*m);
    write_doubles(g, name, v);
  };
  column("temperature", &Row::T);
  column("density", &Row::rho);
  column("pressure", &Row::p);
  column("pressure_error", &Row::p_err);
  column("potential_energy", &Row::u);
  column("potential_energy_error", &Row::u_err);
  column("temperature_measured", &Row::T_meas);
  column("temperature_measured_error", &Row::T_err);
  H5Gclose(g);
  table.commit();
}

const char* kPlot = R"PY(
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
rows = list(csv.DictReader(open(sys.argv[1])))
out, rho_c, p_c, delta = sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
Ts = sorted({float(r["temperature"]) for r in rows})
fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=100)
best = None
for T in Ts:
    sel = sorted([r for r in rows if float(r["temperature"]) == T], key=lambda r: float(r["density"]))
    rho = np.array([float(r["density"]) for r in sel]); p = np.array([float(r["pressure"]) for r in sel])
    e = np.array([float(r["pressure_error"]) for r in sel])
    ax.errorbar(rho, p, yerr=e, marker="o", ms=3, capsize=2, label=f"T = {T:g}")
    x = np.sign(rho - rho_c) * np.abs(rho - rho_c) ** delta
    A = float(np.dot(x, p - p_c) / max(np.dot(x, x), 1e-300))
    res = float(np.sum((p - p_c - A * x) ** 2))
    if best is None or res < best[0]: best = (res, A, T)
if best is not None:
    r = np.linspace(min(float(r["density"]) for r in rows), max(float(r["density"]) for r in rows), 200)
    ax.plot(r, p_c + best[1] * np.sign(r - rho_c) * np.abs(r - rho_c) ** delta, "k--",
            label=f"$p_c + A|\\rho-\\rho_c|^{{{delta:g}}}$sgn, A = {best[1]:.3g} (fit to T = {best[2]:g})")
ax.set_xlabel(r"$\rho$"); ax.set_ylabel("p"); ax.legend(fontsize=7); fig.tight_layout(); fig.savefig(out)
)PY";

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> v;
  std::size_t start = 0;
  while (start < s.size()) {
    const auto c = s.find(',', start);
    v.push_back(std::stod(s.substr(start, c - start)));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  return v;
}
}  // namespace

CLI::App* add_isotherms_command(CLI::App& app) {
  IsothermArgs& a = args;
  auto* c = app.add_subcommand("isotherms", "p(rho) and u(rho) tables for lists of temperatures and densities");
  c->add_option("scene", a.scene, "NVT scene (thermostat + thermo analyzer), e.g. examples/lj-isotherms.toml")->required();
  c->add_option("--set", a.overrides, "override a scene key for every state point (repeatable)");
  c->add_option("-T,--temperatures", a.temperatures, "comma-separated temperatures")->capture_default_str();
  c->add_option("-r,--densities", a.densities, "comma-separated densities")->capture_default_str();
  c->add_option("--density-key", a.density_key, "scene key set to the density")->capture_default_str();
  c->add_option("--temperature-key", a.temperature_keys, "scene keys set to the temperature (repeatable)")
      ->capture_default_str();
  c->add_option("--equilibrate", a.equilibrate, "steps discarded before averaging")->capture_default_str();
  c->add_option("-o,--table", a.table, "table file stem: writes STEM.csv and STEM.h5")->capture_default_str();
  c->add_option("--plot", a.plot, "PNG of p(rho) per T with the critical isotherm (python3-matplotlib)");
  c->add_option("--rho-c", a.rho_c, "critical density of the overlay")->capture_default_str();
  c->add_option("--p-c", a.p_c, "critical pressure of the overlay")->capture_default_str();
  c->add_option("--delta", a.delta, "critical exponent delta of the overlay")->capture_default_str();
  return c;
}

int cmd_isotherms() {
  const IsothermArgs& a = args;
  try {
    const auto Ts = parse_list(a.temperatures), rhos = parse_list(a.densities);
    std::vector<Row> rows;
    const std::string csv = a.table + ".csv", h5 = a.table + ".h5";
    std::ofstream out(csv);
    if (!out) throw RunError(fmt::format("{}: cannot create the table", csv));
    out << "temperature,density,pressure,pressure_error,potential_energy,potential_energy_error,"
           "temperature_measured,temperature_measured_error,seconds\n";
    const auto t0 = std::chrono::steady_clock::now();
    for (double T : Ts)
      for (double rho : rhos) {
        std::vector<std::string> ov = a.overrides;
        ov.push_back(fmt::format("{}={}", a.density_key, rho));
        for (const auto& k : a.temperature_keys) ov.push_back(fmt::format("{}={}", k, T));
        ov.push_back("output.file=\"\"");
        Scene scene = load_scene_file(a.scene, ov);
        std::vector<double> p, u, tm;
        RunOptions opts;
        opts.on_scalar = [&](const std::string& name, std::uint64_t step, double, double v) {
          if (step <= a.equilibrate) return;
          if (name == "pressure") p.push_back(v);
          if (name == "potential_energy") u.push_back(v);
          if (name == "temperature") tm.push_back(v);
        };
        const RunSummary s = run_scene(scene, opts);
        if (p.empty()) throw RunError("no pressure samples after the equilibration: add a thermo analyzer, or more steps");
        const auto bp = block_average(p), bu = block_average(u), bt = block_average(tm);
        Row r{T, rho, bp.mean, bp.error, bu.mean, bu.error, bt.mean, bt.error, s.seconds};
        rows.push_back(r);
        out << fmt::format("{},{},{:.8g},{:.3g},{:.8g},{:.3g},{:.8g},{:.3g},{:.3f}\n", T, rho, r.p, r.p_err, r.u,
                           r.u_err, r.T_meas, r.T_err, r.seconds);
        out.flush();
        std::printf("T = %-6g rho = %-6g  p = %.5f +- %.5f  u = %.5f +- %.5f  T_meas = %.4f  (%zu particles, %.1f s)\n", T,
                    rho, r.p, r.p_err, r.u, r.u_err, r.T_meas, s.particles, s.seconds);
        std::fflush(stdout);
      }
    out.close();
    write_h5(h5, rows);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("modmd isotherms: %zu state points in %.1f s; table %s and %s\n", rows.size(), total, csv.c_str(),
                h5.c_str());
    if (!a.plot.empty()) {
      const std::string py = a.table + ".plot.py";
      std::ofstream(py) << kPlot;
      const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' '{}' {} {} {}", py, csv, a.plot, a.rho_c, a.p_c,
                                          a.delta);
      if (std::system(cmd.c_str()) != 0) {
        std::fprintf(stderr, "modmd isotherms: the plot failed (needs /usr/bin/python3 with matplotlib)\n");
        return 1;
      }
      std::filesystem::remove(py);
      std::printf("  plot: %s\n", a.plot.c_str());
    }
    return 0;
  } catch (const SceneError& e) {
    for (const auto& d : e.diagnostics) std::fprintf(stderr, "%s: error: %s\n", d.where.c_str(), d.message.c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd isotherms: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace modmd::app
