// Every cell geometry and mode of cell-list returns exactly the pair set of an independent
// all-pairs search (exact minimum image), on random, lattice and clustered configurations, 2D
// and 3D, periodic and not, cutoffs from far below the particle spacing up to a third of the
// box, boxes only a few cells wide, and particles exactly on cell boundaries. And the candidate
// pairs examined per particle agree with the geometric expectation for uniform random points:
// rho * V_cell * (S - 1/2), S = cells in the half stencil including the own cell (of which, on
// average, half the members have a larger index).
#include <doctest/doctest.h>

#include <fmt/format.h>
#include <set>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

template <int D>
PairSet listed(const PairList& L, const Particles<D>& p, const Box<D>& box, double r) {
  PairSet s;
  for (std::size_t i = 0; i < p.size(); ++i)
    L.partners(i, [&](std::uint32_t j, bool) {  // either list form
      const Vec<D> d = box.displacement_exact(p.x[i], p.x[j]);
      if (dot<D>(d, d) >= r * r) return;  // the list may hold more (skin); compare within r
      const bool fresh = s.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])}).second;
      REQUIRE(fresh);
    });
  return s;
}
template <int D>
PairSet all_pairs(const Particles<D>& p, const Box<D>& box, double r) {
  PairSet s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const Vec<D> d = box.displacement_exact(p.x[i], p.x[j]);
      if (dot<D>(d, d) < r * r) s.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
  return s;
}

const char* geometries(int D) { return D == 2 ? "square hexagonal triangular" : "cubic hex-prism truncated-octahedral"; }

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a < s.size()) {
    auto b = s.find(' ', a);
    if (b == std::string::npos) b = s.size();
    out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

enum class Config { Random, Lattice, Clustered };

template <int D>
void check(const std::string& geometry, const std::string& mode, double cell_size, double rc, double L, bool periodic,
           Config config, bool on_boundaries, std::uint64_t seed) {
  const int count = D == 2 ? 1500 : 1200;
  std::string lengths = fmt::format("{}", L);
  for (int k = 1; k < D; ++k) lengths += fmt::format(", {}", L * (1.0 + 0.07 * k));
  const std::string scene = fmt::format(R"(
[system]
dimension = {}
seed = {}
[box]
lengths = [{}]
periodic = {}
[[init]]
plugin = "random"
count = {}
[neighbours]
plugin = "cell-list"
geometry = "{}"
mode = "{}"
cell_size = {}
skin = 0.1
[[force]]
plugin = "lennard-jones"
cutoff = {}
[run]
steps = 0
)",
                                        D, seed, lengths, periodic ? "true" : "false", count, geometry, mode, cell_size,
                                        rc);
  Simulation<D> sim(test::scene_from(scene));
  sim.initialize();
  auto& p = sim.particles();
  const Box<D>& box = sim.box();
  Rng rng(seed);
  if (config == Config::Lattice) {  // a square/cubic lattice with spacing ~ L / count^(1/D)
    const int m = static_cast<int>(std::ceil(std::pow(count, 1.0 / D)));
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::size_t r = i;
      for (int k = 0; k < D; ++k) {
        p.x[i][k] = (static_cast<double>(r % static_cast<std::size_t>(m)) + 0.5) * box.length(k) / m;
        r /= static_cast<std::size_t>(m);
      }
    }
  } else if (config == Config::Clustered) {  // three tight clusters, one across a periodic face
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int c = static_cast<int>(i % 3);
      for (int k = 0; k < D; ++k) {
        const double centre = c == 0 ? 0.02 * box.length(k) : (c == 1 ? 0.5 : 0.8) * box.length(k);
        double x = centre + 0.6 * rc * rng.normal();
        if (periodic) x -= box.length(k) * std::floor(x / box.length(k));
        else x = std::clamp(x, 0.0, box.length(k));
        p.x[i][k] = x;
      }
    }
  }
  if (on_boundaries) {  // put particles on planes x_k = m * L / n for several n (square faces,
                        // and the faces between hexagon/triangle rows and cubic layers)
    for (std::size_t i = 0; i < p.size(); i += 4)
      for (int k = 0; k < D; ++k) {
        const int n = 2 + static_cast<int>(rng() % 11);
        p.x[i][k] = box.length(k) * std::floor(p.x[i][k] / box.length(k) * n) / n;
      }
  }
  sim.evaluate(false, false);
  const PairList& list = *sim.pairs();
  const auto got = listed(list, p, box, rc);
  const auto want = all_pairs(p, box, rc);
  INFO(geometry << " " << mode << " cell_size " << cell_size << " rc " << rc << " L " << L
                << (periodic ? " periodic" : " open") << " config " << static_cast<int>(config)
                << (on_boundaries ? " on boundaries" : ""));
  CHECK(got == want);
}
}  // namespace

TEST_CASE_TEMPLATE("every geometry and mode finds exactly the pairs within the cutoff", T, std::integral_constant<int, 2>,
                   std::integral_constant<int, 3>) {
  constexpr int D = T::value;
  const double L = D == 2 ? 24.0 : 12.0;
  for (const auto& g : split(geometries(D)))
    for (bool periodic : {true, false}) {
      for (const char* mode : {"verlet", "cells"})
        for (double cell_size : {1.0, 1.0 / 3.0}) check<D>(g, mode, cell_size, 1.5, L, periodic, Config::Random, true, 2);
      check<D>(g, "verlet", 0.5, 1.5, L, periodic, Config::Random, false, 1);
      check<D>(g, "verlet", 16.0, 1.5, L, periodic, Config::Random, true, 8);  // the largest cell_size
      check<D>(g, "verlet", 1.0, 1.5, L, periodic, Config::Lattice, false, 3);
      check<D>(g, "cells", 0.5, 1.0, L, periodic, Config::Clustered, false, 4);
    }
}

TEST_CASE_TEMPLATE("cutoffs from far below the spacing to a third of the box; boxes a few cells wide", T,
                   std::integral_constant<int, 2>, std::integral_constant<int, 3>) {
  constexpr int D = T::value;
  const double L = D == 2 ? 24.0 : 12.0;
  for (const auto& g : split(geometries(D)))
    for (double rc : {0.05, 0.4, L / 3.0 - 0.1}) {
      check<D>(g, "verlet", 1.0, rc, L, true, Config::Random, false, 5);
      check<D>(g, "cells", 1.0, rc, L, false, Config::Random, true, 6);
    }
  // boxes only about 3 (or 2.2) one-ring cells wide
  for (const auto& g : split(geometries(D)))
    for (double w : {2.2, 3.0, 3.3}) check<D>(g, "verlet", 1.0, 1.5, w * 1.6 * 1.8, true, Config::Random, true, 7);
}

TEST_CASE_TEMPLATE("candidates per particle match the geometric expectation within 3 %", T,
                   std::integral_constant<int, 2>, std::integral_constant<int, 3>) {
  constexpr int D = T::value;
  for (const auto& g : split(geometries(D)))
    for (double cell_size : {1.0, 0.5}) {
      const int count = 20000;
      const std::string scene = fmt::format(R"(
[system]
dimension = {}
[[init]]
plugin = "random"
count = {}
density = 0.8
[neighbours]
plugin = "cell-list"
geometry = "{}"
cell_size = {}
skin = 0.0
[[force]]
plugin = "lennard-jones"
cutoff = 1.6
[run]
steps = 0
)",
                                            D, count, g, cell_size);
      Simulation<D> sim(test::scene_from(scene));
      sim.initialize();
      sim.evaluate(false, false);
      const PairList& L = *sim.pairs();
      const double measured = static_cast<double>(L.candidates) / count;
      // expectation: every cell has volume V / cells; the finder reports the half-stencil size
      const double vcell = sim.box().volume() / static_cast<double>(L.cells);
      const double rho = count / sim.box().volume();
      const double pairs = static_cast<double>(L.pairs()) / count;
      const double ball = D == 2 ? M_PI * 1.6 * 1.6 : 4.0 / 3.0 * M_PI * std::pow(1.6, 3);
      CHECK(pairs == doctest::Approx(0.5 * rho * ball).epsilon(0.03));  // sanity: uniform points
      const double expected = rho * vcell * (L.stencil - 0.5);
      MESSAGE(fmt::format("{} cell_size {}: candidates/particle {:.2f} (expected {:.2f}), cells {}, half stencil "
                          "{:.2f}, pairs/particle {:.2f}",
                          g, cell_size, measured, expected, L.cells, L.stencil, pairs));
      CHECK(measured == doctest::Approx(expected).epsilon(0.03));
      CHECK(measured > pairs);
    }
}
