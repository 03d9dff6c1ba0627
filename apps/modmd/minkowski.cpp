// modmd minkowski CONFIG --radii START:STOP:COUNT [--frame K] [-o out.csv]
// Exact Minkowski functionals of the union of balls (discs) on the particles of one frame of an
// extended XYZ or H5MD file, without running MD: the configuration is read by the from-file
// initializer and measured by the minkowski analyzer in a run of zero steps (docs/minkowski.md).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <toml++/toml.h>
#include <vector>

#include <modmd/error.hpp>
#include <modmd/h5md_reader.hpp>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>

namespace modmd::app {
namespace {
namespace fs = std::filesystem;

struct MinkowskiArgs {
  std::string config, radii, output;
  int frame = -1;
  int dimension = 0;
  bool points = false;
} g_args;

[[noreturn]] void fail(const std::string& m) { throw std::runtime_error(m); }

// shortest representation that reads back to the same double
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// START:STOP:COUNT, STOP included exactly.
std::vector<double> radii_of(const std::string& text) {
  std::stringstream ss(text);
  std::string p0, p1, p2;
  if (!std::getline(ss, p0, ':') || !std::getline(ss, p1, ':') || !std::getline(ss, p2) || p0.empty() || p1.empty())
    fail("--radii must be START:STOP:COUNT, found '" + text + "'");
  const double r0 = std::stod(p0), r1 = std::stod(p1);
  const long cnt = std::stol(p2);
  if (cnt < 1 || !(r1 >= r0) || !(r0 >= 0)) fail("--radii: need 0 <= START <= STOP and COUNT >= 1");
  std::vector<double> radii;
  for (long i = 0; i < cnt; ++i)
    radii.push_back(cnt == 1 ? r0 : r0 + (r1 - r0) * static_cast<double>(i) / static_cast<double>(cnt - 1));
  if (cnt > 1) radii.back() = r1;
  return radii;
}

// The scene that reads the configuration: from-file, and a box for a file without one (free
// space: no periodic axis, so its lengths do not enter the union).
toml::table configuration_scene(int dim) {
  toml::array lengths, init;
  for (int k = 0; k < dim; ++k) lengths.push_back(1.0);
  init.push_back(toml::table{{"plugin", "from-file"},
                             {"path", fs::absolute(g_args.config).string()},
                             {"frame", static_cast<std::int64_t>(g_args.frame)}});
  return toml::table{{"system", toml::table{{"dimension", dim}}},
                     {"box", toml::table{{"lengths", std::move(lengths)}, {"periodic", false}}},
                     {"init", std::move(init)},
                     {"output", toml::table{{"file", ""}}},
                     {"run", toml::table{{"steps", 0}}}};
}

Scene load(const toml::table& t) {
  std::ostringstream os;
  os << t;
  return load_scene_text(os.str(), g_args.config, {}, "");
}

std::string diagnostics_text(const SceneError& e) {
  std::string s;
  for (const auto& d : e.diagnostics) s += (s.empty() ? "" : "; ") + d.message;
  return s;
}

// Whether the configuration read as a `dim`-dimensional one carries radii; SceneError when it
// cannot be read so.
bool read_has_radius(int dim) {
  const Scene scene = load(configuration_scene(dim));
  return with_dimension(scene, [&](auto d) {
    Simulation<d()> sim(scene);
    sim.initialize();
    return sim.particles().has_field(fields::radius);
  });
}

struct Configuration {
  int dim;
  bool has_radius;
};

// The dimension of an H5MD file's box; 0 for any other file.
int h5md_dimension(const std::string& file) {
  try {
    return H5mdFrameReader::dimension_of(file);
  } catch (const H5mdReadError&) {  // not H5MD, or no box in it: from-file tells what is wrong
    return 0;
  }
}

// The dimension given, that of an H5MD file's box, or the one an extended XYZ file reads as:
// 3D first (a 3D file also reads as 2D, the third components dropped), then 2D.
Configuration probe() {
  const int dim = g_args.dimension ? g_args.dimension : h5md_dimension(g_args.config);
  if (dim) return {dim, read_has_radius(dim)};
  try {
    return {3, read_has_radius(3)};
  } catch (const SceneError& e3) {
    try {
      return {2, read_has_radius(2)};
    } catch (const SceneError& e2) {
      if (diagnostics_text(e2) == diagnostics_text(e3)) throw;  // not about the dimension
      throw SceneError({{g_args.config, "read as 3D: " + diagnostics_text(e3)},
                        {g_args.config, "read as 2D: " + diagnostics_text(e2)}});
    }
  }
}

// The first (only) record of the vector observable `name` of the run's output.
std::vector<double> observable(const H5mdFile& f, const std::string& name) {
  const auto e = f.element("/observables/" + name, H5mdFile::Data::floating);
  if (!e) f.fail("has no /observables/" + name);
  return f.doubles(*e, 0);
}

// The raw functionals and phi_nu at the radii, as CSV.
std::string functionals_csv(const H5mdFile& f, int dim, const std::vector<double>& radii) {
  const std::vector<std::string> names = dim == 3 ? std::vector<std::string>{"volume", "area", "mean_curvature", "euler"}
                                                  : std::vector<std::string>{"area", "perimeter", "euler"};
  std::vector<std::vector<double>> cols;
  std::string out = "radius";
  for (const auto& n : names) {
    cols.push_back(observable(f, "minkowski_" + n));
    out += fmt::format(",{}", n);
  }
  for (int nu = 0; nu <= dim; ++nu) {
    cols.push_back(observable(f, "minkowski_phi" + std::to_string(nu)));
    out += fmt::format(",phi{}", nu);
  }
  out += "\n";
  for (std::size_t r = 0; r < radii.size(); ++r) {
    out += num(radii[r]);
    for (const auto& c : cols) out += fmt::format(",{}", num(c.at(r)));
    out += "\n";
  }
  return out;
}

std::string measure(const std::vector<double>& radii) {
  const Configuration c = probe();
  const fs::path out = fs::temp_directory_path() / fmt::format("modmd-minkowski-{}.h5", getpid());
  struct Cleanup {
    fs::path f;
    ~Cleanup() {
      std::error_code ec;
      fs::remove(f, ec);
    }
  } cleanup{out};
  toml::table t = configuration_scene(c.dim);
  toml::array r;
  for (double v : radii) r.push_back(v);
  t.insert_or_assign("analyzer", toml::array{toml::table{{"plugin", "minkowski"},
                                                         {"every", 1},
                                                         {"radii", std::move(r)},
                                                         {"add_particle_radius", c.has_radius && !g_args.points}}});
  t.insert_or_assign("output", toml::table{{"file", out.string()}});
  run_scene(load(t));
  return functionals_csv(H5mdFile(out.string()), c.dim, radii);
}

}  // namespace

CLI::App* add_minkowski_command(CLI::App& app) {
  auto* c = app.add_subcommand("minkowski",
                               "exact Minkowski functionals of the union of balls on a configuration (XYZ or H5MD)");
  c->add_option("config", g_args.config, "extended XYZ (.xyz) or H5MD (.h5) file")->required();
  c->add_option("--radii", g_args.radii, "START:STOP:COUNT (STOP included)")->required();
  c->add_option("--frame", g_args.frame, "frame index (negative: from the end; default -1, the last)");
  c->add_option("-o,--output", g_args.output, "CSV output (default: standard output)");
  c->add_option("--dimension", g_args.dimension, "2 or 3 (default: from the file)");
  c->add_flag("--points", g_args.points, "ignore a radius column (balls of radius R on the centres)");
  return c;
}

int cmd_minkowski() {
  try {
    const std::string csv = measure(radii_of(g_args.radii));
    if (g_args.output.empty()) {
      std::cout << csv;
    } else {
      std::ofstream o(g_args.output);
      if (!(o << csv)) fail("cannot write " + g_args.output);
    }
    return 0;
  } catch (const SceneError& e) {
    std::cerr << "modmd minkowski: " << diagnostics_text(e) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "modmd minkowski: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace modmd::app
