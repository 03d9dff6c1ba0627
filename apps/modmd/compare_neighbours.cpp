// modmd compare neighbours SCENE: every neighbour finder, cell geometry and mode available in the
// scene's dimension, run on the scene's own configuration for a few steps. Prints (and writes as
// CSV) the pairs within the cutoff (checked against brute force), the candidate pairs examined
// per particle beside the geometric expectation rho V_cell (S - 1/2), cells, build / force / step
// times (medians of --repeat runs) and the memory of the list.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "commands.hpp"

namespace modmd::app {

namespace {
struct NeighbourArgs {
  std::string scene;
  std::vector<std::string> overrides;
  std::string csv, plot;
  int repeat = 3;
  std::uint64_t steps = 20;
  bool brute = true;
} nargs;

struct Row {
  std::string finder, geometry, mode;
  std::size_t cells = 0;
  double candidates = 0, expected = 0, pairs = 0, build_s = 0, force_s = 0, step_s = 0;
  std::size_t mem = 0;
  bool exact = true;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

template <int D>
std::set<std::pair<std::int64_t, std::int64_t>> pairs_within(Simulation<D>& sim, double rc) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  const auto& p = sim.particles();
  const PairList& L = *sim.pairs();
  for (std::size_t i = 0; i < p.size(); ++i)
    L.partners(i, [&](std::uint32_t j, bool) {  // either list form
      const Vec<D> d = sim.box().displacement_exact(p.x[i], p.x[j]);
      if (dot<D>(d, d) < rc * rc) s.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    });
  return s;
}

// The resolved scene with `finder` as its [neighbours]: a cell list keeps the scene's cell-list
// keys (skin, cell_size, ...) with the geometry and mode under test; brute force has no keys, so
// none of the other finder's keys go with it. No output file; --steps steps.
std::string scene_with_finder(const std::string& resolved, const std::string& finder, const std::string& geometry,
                              const std::string& mode) {
  toml::table t = toml::parse(resolved, nargs.scene);
  toml::table nb;
  if (finder == "cell-list") {
    if (const toml::table* given = t["neighbours"].as_table(); given && (*given)["plugin"].value_or(std::string()) == finder)
      nb = *given;
    nb.insert_or_assign("geometry", geometry);
    nb.insert_or_assign("mode", mode);
  }
  nb.insert_or_assign("plugin", finder);
  t.insert_or_assign("neighbours", std::move(nb));
  if (toml::table* out = t["output"].as_table()) out->insert_or_assign("file", "");
  if (toml::table* run = t["run"].as_table()) run->insert_or_assign("steps", static_cast<std::int64_t>(nargs.steps));
  std::ostringstream os;
  os << t;
  return os.str();
}

template <int D>
std::vector<Row> compare(const std::string& resolved) {
  std::vector<std::tuple<std::string, std::string, std::string>> combos;
  if (nargs.brute) combos.emplace_back("brute-force", "-", "-");
  const char* geoms = D == 2 ? "square,hexagonal,triangular" : "cubic,hex-prism,truncated-octahedral";
  std::string g;
  for (const char* c = geoms;; ++c) {
    if (*c == ',' || *c == 0) {
      for (const char* mode : {"verlet", "cells"}) combos.emplace_back("cell-list", g, mode);
      g.clear();
      if (*c == 0) break;
    } else {
      g += *c;
    }
  }
  std::vector<Row> rows;
  std::set<std::pair<std::int64_t, std::int64_t>> reference;
  bool have_reference = false;
  for (const auto& [finder, geometry, mode] : combos) {
    Row row{finder, geometry, mode};
    const std::string text = scene_with_finder(resolved, finder, geometry, mode);
    std::vector<double> build, force, step;
    for (int r = 0; r < nargs.repeat; ++r) {
      const Scene scene = load_scene_text(text, nargs.scene, {}, "");
      Simulation<D> sim(scene);
      sim.initialize();
      sim.evaluate(false, false);  // first build: sets up the tiling (exact stencil derivation) untimed
      if (r == 0) {  // the pair set at the initial configuration
        const PairList& L = *sim.pairs();
        const std::size_t n = sim.particles().size();
        double rc = 0;
        for (const auto* f : scene.all(Kind::Force))
          if (f->params.has("cutoff")) rc = std::max(rc, f->params.number("cutoff"));
        const auto within = pairs_within<D>(sim, rc);
        if (!have_reference) {
          reference = within;
          have_reference = true;
        }
        row.exact = within == reference;
        row.pairs = static_cast<double>(within.size()) / static_cast<double>(n);
        row.cells = L.cells;
        row.candidates = L.candidates ? static_cast<double>(L.candidates) / static_cast<double>(n)
                                      : 0.5 * static_cast<double>(n - 1);
        if (L.cells) {
          const double rho = static_cast<double>(n) / sim.box().volume();
          row.expected = rho * sim.box().volume() / static_cast<double>(L.cells) * (L.stencil - 0.5);
        } else {
          row.expected = 0.5 * static_cast<double>(n - 1);
        }
        row.mem = L.j.capacity() * sizeof(std::uint32_t) + L.code.capacity() * sizeof(std::uint16_t) +
                  (L.offset.capacity() + L.image.capacity()) * sizeof(std::uint32_t);
      }
      const RunSummary s = sim.run();
      const double steps = static_cast<double>(std::max<std::uint64_t>(s.steps, 1));
      build.push_back(s.neighbour_seconds / steps);
      force.push_back(s.force_seconds / steps);
      step.push_back(s.seconds / steps);
    }
    row.build_s = median(build);
    row.force_s = median(force);
    row.step_s = median(step);
    std::fprintf(stdout, "%-12s %-21s %-7s cells %8zu  candidates/particle %9.2f (expected %9.2f)  pairs/particle %7.3f%s"
                 "  build %.3g s  force %.3g s  step %.3g s  list %.1f MB\n",
                 row.finder.c_str(), row.geometry.c_str(), row.mode.c_str(), row.cells, row.candidates, row.expected,
                 row.pairs, row.exact ? "" : " (DIFFERENT PAIRS)", row.build_s, row.force_s, row.step_s,
                 static_cast<double>(row.mem) / 1e6);
    std::fflush(stdout);
    rows.push_back(row);
  }
  return rows;
}
}  // namespace

CLI::App* add_compare_neighbours(CLI::App& compare) {
  auto* c = compare.add_subcommand("neighbours", "neighbour finders, cell geometries and modes on a scene");
  c->add_option("scene", nargs.scene, "scene file (TOML)")->required();
  c->add_option("--set", nargs.overrides, "override a scene key: section.key=value");
  c->add_option("--csv", nargs.csv, "write the table as CSV");
  c->add_option("--plot", nargs.plot, "write a PNG bar chart of step time and candidates");
  c->add_option("--repeat", nargs.repeat, "runs per combination; times are medians")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_option("--steps", nargs.steps, "steps per run")->capture_default_str()->check(CLI::PositiveNumber);
  c->add_flag("!--no-brute-force", nargs.brute, "skip the O(N^2) reference (large N); pairs are then compared with the first cell list");
  return c;
}

int cmd_compare_neighbours() {
  try {
    Scene probe = load_scene_file(nargs.scene, nargs.overrides);
    const auto rows = with_dimension(probe, [&](auto d) { return compare<d()>(probe.resolved_toml); });
    bool all_exact = true;
    for (const auto& r : rows) all_exact &= r.exact;
    if (!nargs.csv.empty()) {
      std::ofstream f(nargs.csv);
      f << "finder,geometry,mode,cells,candidates_per_particle,pairs_per_particle,build_s,force_s,step_s,mem_bytes,"
           "expected_candidates_per_particle\n";
      for (const auto& r : rows)
        f << fmt::format("{},{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{},{:.6g}\n", r.finder, r.geometry, r.mode,
                         r.cells, r.candidates, r.pairs, r.build_s, r.force_s, r.step_s, r.mem, r.expected);
      if (!f) throw RunError(nargs.csv + ": cannot write");
    }
    if (!nargs.plot.empty()) {
      if (nargs.csv.empty()) throw RunError("--plot needs --csv (the plot is drawn from the table)");
      return cmd_python_tool("bars", {nargs.csv, "-o", nargs.plot});
    }
    if (!all_exact) {
      std::fprintf(stderr, "modmd: error: some finder returned a different pair set than the reference\n");
      return 1;
    }
    return 0;
  } catch (const SceneError& e) {
    std::fprintf(stderr, "%s", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace modmd::app
