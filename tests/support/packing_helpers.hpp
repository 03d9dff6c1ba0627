#pragma once
// Shared by the packing tests (lubachevsky-stillinger, soft-compress, lattice, packing): a scene
// loaded into a Simulation, the numbers of a packer's JSON report, the smallest relative gap by an
// independent all-pairs search, the packing fraction, and a lubachevsky-stillinger scene.
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>

#include "scene_helpers.hpp"

namespace packing_test {

using namespace modmd;

template <int D>
struct Loaded {
  Scene scene;
  std::unique_ptr<Simulation<D>> sim;
  explicit Loaded(const std::string& toml) : scene(load_scene_text(toml, "<test scene>", {}, "")) {
    sim = std::make_unique<Simulation<D>>(scene);
    sim->initialize();
  }
  Particles<D>& p() { return sim->particles(); }
  Box<D>& box() { return sim->box(); }
};

// Numbers of a one-line JSON report ("key": number).
inline std::map<std::string, double> read_report(const std::string& file) {
  std::ifstream in(file);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  std::map<std::string, double> m;
  const std::regex re("\"([a-z_]+)\": ([-+0-9.eE]+)");
  for (auto it = std::sregex_iterator(s.begin(), s.end(), re); it != std::sregex_iterator(); ++it)
    m[(*it)[1].str()] = std::stod((*it)[2].str());
  return m;
}

// Independent check: every pair by brute force with the exact minimum image; returns the
// smallest gap r_ij - R_i - R_j divided by the smaller radius of the pair.
template <int D>
double min_relative_gap(const Particles<D>& p, const Box<D>& box) {
  const auto& R = p.field("radius");
  double g = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double r2 = 0;
      for (int k = 0; k < D; ++k) {
        double d = p.x[i][k] - p.x[j][k];
        d -= box.length(k) * std::round(d / box.length(k));
        r2 += d * d;
      }
      g = std::min(g, (std::sqrt(r2) - R[i] - R[j]) / std::min(R[i], R[j]));
    }
  return g;
}

template <int D>
double packing_fraction(const Particles<D>& p, const Box<D>& box) {
  const auto& R = p.field("radius");
  double v = 0;
  for (std::size_t i = 0; i < p.size(); ++i) v += D == 3 ? 4.0 / 3.0 * M_PI * std::pow(R[i], 3) : M_PI * R[i] * R[i];
  return v / box.volume();
}

inline std::string ls_scene(int dim, int count, const std::string& extra, std::uint64_t seed = 7) {
  return fmt::format(R"([system]
dimension = {}
seed = {}
[[init]]
plugin = "lubachevsky-stillinger"
count = {}
quiet = true
{}
[run]
steps = 0
)",
                     dim, seed, count, extra);
}

}  // namespace packing_test
