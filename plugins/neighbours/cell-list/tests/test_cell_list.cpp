// cell-list must return exactly the pair set of an independent all-pairs search (exact minimum
// image) for the same list radius: random configurations in 2D and 3D, periodic and not, boxes
// 2 to 3 cells wide, and particles placed exactly on cell faces and box faces.
#include <doctest/doctest.h>

#include <tuple>

#include <fmt/format.h>
#include <modmd/parallel.hpp>
#include <modmd/state.hpp>

#include <algorithm>
#include <cstdlib>
#include <array>
#include <memory>
#include <set>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
template <int D>
std::set<std::pair<std::int64_t, std::int64_t>> listed(const Simulation<D>& sim, const Particles<D>& p) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  const PairList& L = *sim.pairs();
  for (std::size_t i = 0; i < p.size(); ++i)
    L.partners(i, [&](std::uint32_t j, bool) {  // either list form
      auto a = p.id[i], b = p.id[j];
      const bool fresh = s.insert({std::min(a, b), std::max(a, b)}).second;
      REQUIRE(fresh);  // every pair once
    });
  return s;
}
template <int D>
std::set<std::pair<std::int64_t, std::int64_t>> all_pairs(const Particles<D>& p, const Box<D>& box, double r) {
  std::set<std::pair<std::int64_t, std::int64_t>> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double r2 = 0;
      for (int k = 0; k < D; ++k) {
        double d = p.x[i][k] - p.x[j][k];
        if (box.periodic(k)) d -= box.length(k) * std::round(d / box.length(k));
        r2 += d * d;
      }
      if (r2 < r * r) s.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
  return s;
}
// An LJ melt from an fcc lattice (in.lj's state) with the given list form; `extra` goes before [run].
std::string lj_melt_scene(int cells, const char* compact, int steps, int threads, const std::string& extra = "",
                          double temperature = 1.44) {
  return fmt::format(R"(
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [{cells}, {cells}, {cells}]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = {temperature}
[neighbours]
plugin = "cell-list"
compact = {compact}
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
{extra}
[run]
steps = {steps}
threads = {threads}
)",
                     fmt::arg("cells", cells), fmt::arg("compact", compact), fmt::arg("extra", extra),
                     fmt::arg("steps", steps), fmt::arg("threads", threads), fmt::arg("temperature", temperature));
}
// The finder of a scene, made directly (not through a Simulation), so that a test drives its
// setup, builds and checkpoints itself; the scene holds the plugin library and must outlive it.
std::unique_ptr<NeighbourFinder<3>> make_finder(const Scene& scene) {
  const ComponentSpec* spec = scene.find(Kind::NeighbourFinder);
  REQUIRE(spec);
  auto* f = dynamic_cast<NeighbourFinder<3>*>(spec->plugin->manifest->make3(spec->params));
  REQUIRE(f);
  return std::unique_ptr<NeighbourFinder<3>>(f);
}
// n particles at uniformly random positions in the cube [0, L)^3.
void place_randomly(Particles<3>& P, std::size_t n, double L, Rng& rng) {
  P.resize(n);
  for (auto& x : P.x)
    for (int k = 0; k < 3; ++k) x[k] = rng.uniform(0.0, L);
}
// Positions indexed by particle id (the order the particles had at the start).
std::vector<Vec<3>> positions_by_id(const Particles<3>& p) {
  std::vector<Vec<3>> by_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) by_id[static_cast<std::size_t>(p.id[i])] = p.x[i];
  return by_id;
}
// Largest coordinate difference of a and b as nearest images in a periodic cube of side L
// (positions are wrapped into the box at list builds, whose steps a re-sort moves).
double max_image_difference(const std::vector<Vec<3>>& a, const std::vector<Vec<3>>& b, double L) {
  double err = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double d = a[i][k] - b[i][k];
      err = std::max(err, std::fabs(d - L * std::round(d / L)));
    }
  return err;
}

template <int D>
void check(double cells_wide, bool periodic, int count, std::uint64_t seed, bool on_faces) {
  const double rc = 1.2, skin = 0.3, r = rc + skin;
  const double L = cells_wide * r;
  std::string lengths = fmt::format("{}", L);
  for (int k = 1; k < D; ++k) lengths += fmt::format(", {}", L * (1.0 + 0.1 * k));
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
skin = {}
[[force]]
plugin = "lennard-jones"
cutoff = {}
[run]
steps = 0
)",
                                        D, seed, lengths, periodic ? "true" : "false", count, skin, rc);
  Simulation<D> sim(test::scene_from(scene));
  sim.initialize();
  auto& p = sim.particles();
  if (on_faces) {  // snap every third particle onto a cell face (and some onto the box face 0)
    for (std::size_t i = 0; i < p.size(); i += 3)
      for (int k = 0; k < D; ++k) {
        const double Lk = sim.box().length(k);
        const int n = std::max(1, int(std::floor(Lk / r)));
        const double a = Lk / n;
        p.x[i][k] = a * std::floor(p.x[i][k] / a);
      }
  }
  sim.evaluate(false, false);  // builds the list
  const auto got = listed(sim, p);
  const auto want = all_pairs(p, sim.box(), sim.pairs()->radius);
  CAPTURE(cells_wide);
  CAPTURE(periodic);
  CAPTURE(D);
  CHECK(want.size() > 0);
  CHECK(got == want);
}
}  // namespace

TEST_CASE("cell-list equals all-pairs search, 3D") {
  for (bool periodic : {true, false})
    for (double w : {2.0, 2.5, 3.0, 3.5, 5.2}) {
      check<3>(w, periodic, 300, 11, false);
      check<3>(w, periodic, 300, 12, true);
    }
}
TEST_CASE("cell-list equals all-pairs search, 2D") {
  for (bool periodic : {true, false})
    for (double w : {2.0, 2.5, 3.0, 3.5, 7.3}) {
      check<2>(w, periodic, 200, 21, false);
      check<2>(w, periodic, 200, 22, true);
    }
}
TEST_CASE("cell-list after the particles moved: rebuilds keep it exact") {
  // A short LJ run from a lattice: the list stays a superset of the pairs within the cutoff.
  const std::string scene = R"(
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [5, 5, 5]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 3.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[run]
steps = 300
)";
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  const auto sum = sim.run();
  CHECK(sum.neighbour_builds > 3);
  auto& p = sim.particles();
  const auto got = listed(sim, p);
  const auto within_rc = all_pairs(p, sim.box(), 2.5);
  for (const auto& pr : within_rc) CHECK(got.count(pr) == 1);
}

// |F| / r of the 12-6 pair at squared distance r2 (epsilon = sigma = 1).
double lj_force_over_r(double r2) {
  const double s6 = 1.0 / (r2 * r2 * r2);
  return 24.0 * s6 * (2.0 * s6 - 1.0) / r2;
}
// The reference of the rebuild tests: 12-6 LJ forces (epsilon = sigma = 1, truncated at r_c)
// summed over every pair within r_c, found through a grid of cells at least r_c wide with the
// exact minimum image (no list, no skin, no rebuild rule).
std::vector<Vec<3>> lj_forces_all_pairs(const Particles<3>& p, const Box<3>& box, double rc) {
  const std::size_t n = p.size();
  std::array<int, 3> g;
  for (int k = 0; k < 3; ++k) g[k] = std::max(1, int(std::floor(box.length(k) / rc)));
  auto cell = [&](const Vec<3>& x, int k) {
    const double L = box.length(k);
    const double u = x[k] - L * std::floor(x[k] / L);
    return std::min(g[k] - 1, int(u / L * g[k]));
  };
  std::vector<std::vector<std::size_t>> cells(std::size_t(g[0]) * g[1] * g[2]);
  for (std::size_t i = 0; i < n; ++i)
    cells[(std::size_t(cell(p.x[i], 2)) * g[1] + cell(p.x[i], 1)) * g[0] + cell(p.x[i], 0)].push_back(i);
  std::vector<Vec<3>> f(n, Vec<3>{});
  for (std::size_t i = 0; i < n; ++i) {
    std::set<std::size_t> seen;  // (small boxes: a cell can come up twice)
    const int c0 = cell(p.x[i], 0), c1 = cell(p.x[i], 1), c2 = cell(p.x[i], 2);
    for (int a = -1; a <= 1; ++a)
      for (int b = -1; b <= 1; ++b)
        for (int c = -1; c <= 1; ++c) {
          const std::size_t id = (std::size_t((c2 + c + g[2]) % g[2]) * g[1] + (c1 + b + g[1]) % g[1]) * g[0] +
                                 (c0 + a + g[0]) % g[0];
          if (!seen.insert(id).second) continue;
          for (std::size_t j : cells[id]) {
            if (j == i) continue;
            const Vec<3> d = box.displacement_exact(p.x[i], p.x[j]);
            const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (r2 >= rc * rc) continue;
            const double fr = lj_force_over_r(r2);
            for (int k = 0; k < 3; ++k) f[i][k] += fr * d[k];
          }
        }
  }
  return f;
}
// The same in any dimension, all pairs directly (small systems).
template <int D>
std::vector<Vec<D>> lj_forces_brute(const Particles<D>& p, const Box<D>& box, double rc) {
  std::vector<Vec<D>> f(p.size(), Vec<D>{});
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (j == i) continue;
      const Vec<D> d = box.displacement_exact(p.x[i], p.x[j]);
      double r2 = 0;
      for (int k = 0; k < D; ++k) r2 += d[k] * d[k];
      if (r2 >= rc * rc) continue;
      const double fr = lj_force_over_r(r2);
      for (int k = 0; k < D; ++k) f[i][k] += fr * d[k];
    }
  return f;
}
// Runs `scene` and compares the forces after every step (the thermo samples) with
// reference(particles, box, 2.5); returns the list builds and counts the steps checked.
template <int D, class Reference>
std::uint64_t check_forces_every_step(const std::string& scene, const std::vector<std::string>& overrides,
                                      std::uint64_t& steps_checked, Reference reference) {
  Simulation<D> sim(test::scene_from(scene, overrides));
  sim.initialize();
  RunOptions opts;
  double worst = 0;
  steps_checked = 0;
  opts.on_scalar = [&](const std::string& name, std::uint64_t, double, double) {
    if (name != "temperature") return;
    const auto& p = sim.particles();
    const auto want = reference(p, sim.box(), 2.5);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int k = 0; k < D; ++k) worst = std::max(worst, std::fabs(p.f[i][k] - want[i][k]) / (1.0 + std::fabs(want[i][k])));
    ++steps_checked;
  };
  const auto sum = sim.run(opts);
  CHECK(worst < 1e-9);
  return sum.neighbour_builds;
}
std::uint64_t check_forces_every_step(const std::string& scene, const std::vector<std::string>& overrides,
                                      std::uint64_t& steps_checked) {
  return check_forces_every_step<3>(scene, overrides, steps_checked, lj_forces_all_pairs);
}
template <int D>
std::uint64_t check_forces_brute_every_step(const std::string& scene, const std::vector<std::string>& overrides) {
  std::uint64_t checked = 0;
  return check_forces_every_step<D>(scene, overrides, checked, lj_forces_brute<D>);
}
// Every step sampled (the checks run in the sampling callback), no trajectory.
const char* const sampled_every_step = R"([[analyzer]]
plugin = "thermo"
every = 1
[output]
trajectory_every = 0)";
std::string hot_melt_scene(int cells, int steps, int threads) {
  return lj_melt_scene(cells, "\"auto\"", steps, threads, sampled_every_step, 3.0);
}
// Two particles in a periodic cube of side L, LJ, no re-sorting, every step sampled.
std::string pair_scene(double L, const std::string& positions, const std::string& velocities, int steps) {
  return fmt::format(R"(
[box]
lengths = [{0}, {0}, {0}]
[[init]]
plugin = "particles"
positions = [{1}]
velocities = [{2}]
[neighbours]
plugin = "cell-list"
sort_every = 0
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
{3}
[run]
steps = {4}
)",
                     L, positions, velocities, sampled_every_step, steps);
}

TEST_CASE("rebuild = exact: the forces equal an all-pairs sum after every step, with fewer builds than half-skin") {
  // A hot LJ melt (T = 3) from fcc: 256 atoms (box 6.7, 2.4 list radii), 500 atoms, and 8788
  // atoms on 2 threads (the threaded passes of the check). Reference: lj_forces_all_pairs.
  struct Case {
    int cells, steps, threads;
  };
  for (const Case c : {Case{4, 300, 1}, Case{5, 300, 1}, Case{13, 60, 2}}) {
    CAPTURE(c.cells);
    std::uint64_t checked = 0;
    const auto exact = check_forces_every_step(hot_melt_scene(c.cells, c.steps, c.threads), {}, checked);
    CHECK(checked == std::uint64_t(c.steps) + 1);
    const auto half = check_forces_every_step(hot_melt_scene(c.cells, c.steps, c.threads),
                                              {"neighbours.rebuild=\"half-skin\""}, checked);
    CHECK(checked == std::uint64_t(c.steps) + 1);
    CAPTURE(exact);
    CAPTURE(half);
    CHECK(exact > 1);
    CHECK(double(exact) < 0.85 * double(half));  // the point of the exact test: fewer builds
  }
}

TEST_CASE("rebuild = exact: 2D and cells with a basis (hexagonal, truncated octahedra), forces of all pairs") {
  // Hot LJ melts in 2D (hexagonal lattice, 432 particles) and 3D (500 atoms), cell geometries
  // with one site per cell and with two (the test's search reaches a conventional diagonal
  // further there). Reference: lj_forces_brute after every step.
  const std::string s2 = R"(
[system]
dimension = 2
[[init]]
plugin = "lattice"
lattice = "hexagonal"
cells = [18, 12]
density = 0.7
[[init]]
plugin = "maxwell-boltzmann"
temperature = 2.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
)" + std::string(sampled_every_step) + R"(
[run]
steps = 300
)";
  for (const char* g : {"square", "hexagonal"}) {
    CAPTURE(g);
    const auto exact = check_forces_brute_every_step<2>(s2, {std::string("neighbours.geometry=\"") + g + "\""});
    const auto half = check_forces_brute_every_step<2>(
        s2, {std::string("neighbours.geometry=\"") + g + "\"", "neighbours.rebuild=\"half-skin\""});
    CAPTURE(exact);
    CAPTURE(half);
    CHECK(exact < half);
  }
  for (const char* g : {"truncated-octahedral", "hex-prism"}) {
    CAPTURE(g);
    const auto exact = check_forces_brute_every_step<3>(hot_melt_scene(5, 200, 1), {std::string("neighbours.geometry=\"") + g + "\""});
    const auto half = check_forces_brute_every_step<3>(
        hot_melt_scene(5, 200, 1), {std::string("neighbours.geometry=\"") + g + "\"", "neighbours.rebuild=\"half-skin\""});
    CAPTURE(exact);
    CAPTURE(half);
    CHECK(exact < half);
  }
}

TEST_CASE("rebuild = exact: a pair that closes the skin while neither moved the skin is caught") {
  // Two particles 2.81 apart (list radius 2.8: not listed) approach along x, one twice as fast:
  // after 11 steps of 0.02 + 0.01 they are 2.48 apart, within the cutoff 2.5, while the faster
  // has moved 0.22 (more than skin/2, less than the skin) and the slower 0.11. Only the pair
  // test can see it. Reference: lj_forces_all_pairs after every step.
  const std::string scene = pair_scene(20, "5, 10, 10, 7.81, 10, 10", "4, 0, 0, -2, 0, 0", 14);
  std::uint64_t checked = 0;
  const auto exact = check_forces_every_step(scene, {}, checked);
  CHECK(checked == 15);
  CHECK(exact == 2);  // step 0 and the step the pair came within r_c (half-skin: also at step 8)
  const auto half = check_forces_every_step(scene, {"neighbours.rebuild=\"half-skin\""}, checked);
  CHECK(half == 2);
  // 10 steps: the pair is still beyond r_c; half-skin rebuilt at step 8, exact not at all
  CHECK(check_forces_every_step(scene, {"run.steps=10"}, checked) == 1);
  CHECK(check_forces_every_step(scene, {"run.steps=10", "neighbours.rebuild=\"half-skin\""}, checked) == 2);
}

TEST_CASE("rebuild = exact: a pair listed without minimum image that gets a nearer image is caught") {
  // A box of 2 list radii (5.6): A at x = 0.05 and B at 2.79 are listed with their plain
  // difference (2.74 < L/2). A moves -x by 0.02 per step, B +x by 0.01: after 13 steps the
  // plain difference is 3.13 > L/2 and the image across the face is 2.47 apart, within the
  // cutoff, while A has moved 0.26 (less than the skin). The force loop takes listed-plain pairs
  // without minimum image, so the list must be rebuilt. Reference: lj_forces_all_pairs.
  const std::string scene = pair_scene(5.6, "0.05, 2.8, 2.8, 2.79, 2.8, 2.8", "-4, 0, 0, 2, 0, 0", 14);
  std::uint64_t checked = 0;
  CHECK(check_forces_every_step(scene, {}, checked) == 2);
  CHECK(checked == 15);
  // (the build counts matter here: the AVX-512 kernel takes the minimum image of a whole chunk
  // of 8 that reaches a row's cross-face part, this pair's too, so only the portable kernel's
  // forces show a missed rebuild; MODMD_NO_AVX512=1 runs it)
  CHECK(check_forces_every_step(scene, {"run.steps=11"}, checked) == 1);  // (half-skin: a rebuild at step 8)
}

TEST_CASE("re-sorting by cell keeps ids and physics (up to summation order)") {
  const std::string scene = R"(
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [5, 5, 5]
density = 0.8442
[[init]]
plugin = "maxwell-boltzmann"
temperature = 3.0
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[integrator]
plugin = "velocity-verlet"
dt = 0.002
[run]
steps = 60
)";
  auto final_state = [&](const char* sort) {
    Simulation<3> sim(test::scene_from(scene, {std::string("neighbours.sort_every=") + sort}));
    sim.initialize();
    sim.run();
    const auto& p = sim.particles();
    return std::make_pair(positions_by_id(p), p.id);
  };
  const auto [plain, ids_plain] = final_state("0");
  const auto [sorted, ids_sorted] = final_state("1");
  CHECK(ids_plain != ids_sorted);  // the sort did reorder the particles
  CHECK(max_image_difference(plain, sorted, std::cbrt(500 / 0.8442)) < 1e-9);
}

// Pencil order with several pencils (pencil_particles small: 3 x 3 pencils in a box of 16.8
// sigma). References: the unsorted run (the same trajectory up to summation order, compared by
// id as nearest images) and the all-pairs search (every pair within r_c listed once, after
// rebuilds in the sorted order, in both list forms).
TEST_CASE("re-sorting into several pencils keeps every pair and the trajectory") {
  const double L = std::cbrt(4000 / 0.8442);
  auto final_state = [&](const char* sort, const char* compact) {
    Simulation<3> sim(test::scene_from(lj_melt_scene(10, compact, 80, 1),
                                       {std::string("neighbours.sort_every=") + sort, "neighbours.pencil_particles=150"}));
    sim.initialize();
    const auto sum = sim.run();
    auto& p = sim.particles();
    const auto got = listed(sim, p);
    std::size_t missing = 0;
    for (const auto& pr : all_pairs(p, sim.box(), 2.5)) missing += got.count(pr) != 1;
    CHECK(missing == 0);
    CHECK(sum.neighbour_builds > 3);
    // pencil order: the first particles are those of the first pencil (x and y below a third of
    // L; a particle may have moved up to skin/2 since the sort, also across the periodic face)
    std::size_t first_pencil = 0;
    auto low = [&](double x) { return (x > L - 1.0 ? x - L : x) < L / 3 + 1.0; };
    for (std::size_t i = 0; i < 200; ++i) first_pencil += low(p.x[i][0]) && low(p.x[i][1]);
    return std::make_tuple(positions_by_id(p), p.id, first_pencil);
  };
  const auto [plain, ids_plain, fp_plain] = final_state("0", "\"never\"");
  for (const std::string compact : {"\"never\"", "\"always\""}) {
    CAPTURE(compact);
    const auto [sorted, ids_sorted, fp_sorted] = final_state("2", compact.c_str());
    CHECK(ids_plain != ids_sorted);
    CHECK(fp_sorted == 200);  // (the unsorted lattice order starts with a whole row in x)
    CHECK(fp_plain < 100);
    CHECK(max_image_difference(plain, sorted, L) < 1e-8);
  }
}

// Rows grouped by pencil. Reference: a second cell list built on the same particles without a
// sort, whose rows hold the same partners in the stencil's order (ungrouped).
TEST_CASE("after a sort into pencils every row's partners come pencil by pencil, its own first") {
  // 2 x 2 pencils of ~47,000 particles: a neighbouring pencil is more than 2^15 indices away,
  // so each switch between pencils within a row costs an escape in the compact form
  const std::size_t n = 186624;
  const double L = std::cbrt(n / 0.8442);
  std::vector<Scene> scenes;  // (they hold the plugin libraries: alive as long as the finders)
  scenes.reserve(2);
  auto make = [&](const char* pencil_particles) {
    scenes.push_back(test::scene_from(fmt::format(R"(
[box]
lengths = [{L}, {L}, {L}]
[neighbours]
plugin = "cell-list"
compact = "always"
sort_every = 1
pencil_particles = {pp}
[[force]]
plugin = "lennard-jones"
[run]
steps = 0
)",
                                                  fmt::arg("L", L), fmt::arg("pp", pencil_particles))));
    return make_finder(scenes.back());
  };
  Box<3> box({L, L, L}, {true, true, true});
  Particles<3> P;
  Rng rng(17);
  place_randomly(P, n, L, rng);
  SetupContext<3> ctx{P, box, rng, 0.005, {}};
  auto grouped = make("5000");
  grouped->setup(ctx, 2.5);
  grouped->build(P, box);
  for (auto& x : P.x) x[0] = std::fmod(x[0] + 0.2, L);  // beyond 3/4 of skin / 2: the sort is due
  REQUIRE(grouped->sort_due());
  std::vector<std::uint32_t> order;
  grouped->sort_order(P, order);
  REQUIRE(order.size() == n);
  P.reorder(order);
  grouped->build(P, box);
  StateArchive a;
  grouped->save_state(a);
  const auto& bounds = a.u64("pencils");
  REQUIRE(bounds.size() == 5);  // 2 x 2 pencils
  auto pencil = [&](std::uint32_t j) {
    return static_cast<int>(std::upper_bound(bounds.begin(), bounds.end(), j) - bounds.begin()) - 1;
  };
  auto plain = make("1e9");
  plain->setup(ctx, 2.5);
  plain->build(P, box);
  const PairList& lg = grouped->pairs();
  const PairList& lp = plain->pairs();
  REQUIRE(lg.compact);
  REQUIRE(lp.compact);
  std::size_t rows_across = 0, bad_rows = 0, lost = 0, blocks = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::array<std::vector<std::uint32_t>, 2> g, u;  // (plain part, part across a periodic face)
    lg.partners(i, [&](std::uint32_t j, bool across) { g[across].push_back(j); });
    lp.partners(i, [&](std::uint32_t j, bool across) { u[across].push_back(j); });
    bool several = false, ok = true;
    for (int part = 0; part < 2; ++part) {
      // each pencil in one block; in the plain part the row's own pencil first
      std::vector<int> seen;
      for (const std::uint32_t j : g[part])
        if (seen.empty() || seen.back() != pencil(j)) seen.push_back(pencil(j));
      auto sorted = seen;
      std::sort(sorted.begin(), sorted.end());
      ok &= std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
      if (part == 0 && !seen.empty() && std::count(seen.begin(), seen.end(), pencil(static_cast<std::uint32_t>(i))))
        ok &= seen.front() == pencil(static_cast<std::uint32_t>(i));
      several |= seen.size() > 1;
      blocks += seen.size();
      // the same partners as the ungrouped build
      auto gs = g[part], us = u[part];
      std::sort(gs.begin(), gs.end());
      std::sort(us.begin(), us.end());
      lost += gs != us;
    }
    rows_across += several;
    bad_rows += !ok;
  }
  CHECK(lost == 0);
  CHECK(bad_rows == 0);
  CHECK(rows_across > n / 10);  // (rows within the list radius of a pencil face: about a third)
  CHECK(lg.pairs() == lp.pairs());
  auto escapes = [](const PairList& l) {
    std::size_t e = 0;
    for (std::size_t q = 0; q + 8 < l.code.size();) {
      const bool esc = l.code[q] == PairList::escape;
      e += esc;
      q += esc ? 3 : 1;
    }
    return e;
  };
  // grouped: at most one escape per block (the own pencil's block begins near i: none there);
  // in the stencil's order each switch back and forth between pencils is one (measured: 0.29
  // against 0.55 per row; with the earlier form of differences 0.39 against 1.49)
  CHECK(escapes(lg) <= blocks);
  CHECK(escapes(lg) * 3 < escapes(lp) * 2);
  MESSAGE("escapes per row: grouped ", double(escapes(lg)) / n, ", in the stencil's order ", double(escapes(lp)) / n);
  // on 2 threads (each starts its rows in its own pencil): the same rows, word for word
  const std::vector<std::uint16_t> one = lg.code;
  REQUIRE(resolve_threads(2) == 2);
  grouped->build(P, box);
  resolve_threads(1);
  CHECK(grouped->pairs().code == one);
}

// The compact list form (PairList: 16-bit differences, escapes for the rest) against the plain
// form of the same build. Reference: the plain list, entry by entry; the encoding must be
// lossless and keep the order, so the forces are bit-identical. The pair layer walks the compact
// form by rows, so the plain form is walked by rows too (it would go by entries for short rows,
// which sums in another order).
namespace {
struct PlainByRows {
  PlainByRows() { setenv("MODMD_PAIR_TRAVERSAL", "rows", 1); }
  ~PlainByRows() { unsetenv("MODMD_PAIR_TRAVERSAL"); }
  PlainByRows(const PlainByRows&) = delete;
  PlainByRows& operator=(const PlainByRows&) = delete;
};

std::string compact_scene(int count, double L, const char* compact, const char* extra = "") {
  return fmt::format(R"(
[system]
dimension = 3
seed = 5
[box]
lengths = [{L}, {L}, {L}]
[[init]]
plugin = "random"
count = {count}
[neighbours]
plugin = "cell-list"
compact = {compact}
[[force]]
plugin = "lennard-jones"
cutoff = 1.2
{extra}
[run]
steps = 0
)",
                     fmt::arg("L", L), fmt::arg("count", count), fmt::arg("compact", compact), fmt::arg("extra", extra));
}
}  // namespace

TEST_CASE("compact list form: the plain form's pairs in its order, escapes included; forces bit-identical") {
  const PlainByRows by_rows;
  // 40000 particles in random order: differences between successive partners often exceed
  // 16 bits, so the escape words are exercised as well as the plain words.
  Simulation<3> a(test::scene_from(compact_scene(40000, 40.0, "\"always\"")));
  Simulation<3> b(test::scene_from(compact_scene(40000, 40.0, "\"never\"")));
  a.initialize();
  b.initialize();
  a.evaluate(false, false);
  b.evaluate(false, false);
  const PairList& la = *a.pairs();
  const PairList& lb = *b.pairs();
  REQUIRE(la.compact);
  REQUIRE_FALSE(lb.compact);
  CHECK(la.j.empty());
  CHECK(la.pairs() == lb.pairs());
  CHECK(lb.pairs() > 100000);
  std::size_t escapes = 0, words = 0;
  for (std::size_t q = 0; q + 8 < la.code.size();) {
    const bool esc = la.code[q] == PairList::escape;
    escapes += esc;
    q += esc ? 3 : 1;
    ++words;
  }
  CHECK(escapes > 1000);              // the escape path is used ...
  CHECK(escapes < lb.pairs() / 2);    // ... and the 16-bit words are the rule
  CHECK(words == la.pairs());
  bool same = true;
  std::size_t seen = 0;
  for (std::size_t i = 0; i < a.particles().size() && same; ++i) {
    std::vector<std::pair<std::uint32_t, bool>> ra, rb;
    la.partners(i, [&](std::uint32_t j, bool across) { ra.emplace_back(j, across); });
    lb.partners(i, [&](std::uint32_t j, bool across) { rb.emplace_back(j, across); });
    same = ra == rb;
    seen += ra.size();
  }
  CHECK(same);
  CHECK(seen == lb.pairs());
  CHECK(a.particles().f == b.particles().f);  // bit for bit
  // (compact list: 2-byte words plus escapes; the plain list: 4 bytes per pair)
  CHECK(la.code.size() * 2 < lb.j.size() * 4 * 3 / 4);
}

TEST_CASE("compact list form: the same trajectory as the plain form, 1 and 2 threads") {
  const PlainByRows by_rows;
  // Reference: the plain list. Same pairs in the same order: bit-identical positions.
  auto run = [](const char* compact, int threads) {
    const std::string scene = lj_melt_scene(10, compact, 200, threads);
    Simulation<3> sim(test::scene_from(scene));
    sim.initialize();
    const auto sum = sim.run();
    CHECK(sum.neighbour_builds > 10);
    CHECK(sim.pairs()->compact == (std::string(compact) == "\"always\""));
    return sim.particles().x;
  };
  for (int t : {1, 2}) {
    CAPTURE(t);
    CHECK(run("\"always\"", t) == run("\"never\"", t));
  }
}

TEST_CASE("compact list form with bonded forces: the plain form's bridges and trajectory, 1 and 2 threads") {
  const PlainByRows by_rows;
  // Reference: the plain list. The pair layer keeps the bridges by pair ordinal in either form
  // (and carries them by id through rebuilds and re-sorts), so the same pairs in the same order
  // give bit-identical positions, bridge counts and dissipated energies.
  auto run = [](const char* compact, int threads) {
    Simulation<3> sim(test::scene_from(fmt::format(R"(
[system]
dimension = 3
seed = 11
[[init]]
plugin = "lattice"
lattice = "sc"
cells = [14, 14, 14]
spacing = 1.02
[[init]]
plugin = "radii"
mean_radius = 0.5
[[init]]
plugin = "maxwell-boltzmann"
temperature = 0.3
[neighbours]
plugin = "cell-list"
skin = 0.2
compact = {}
sort_every = 20
[[force]]
plugin = "capillary-bridge"
f0 = 0.5
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[run]
steps = 200
threads = {}
)",
                                                   compact, threads)));
    sim.initialize();
    const auto sum = sim.run();
    CHECK(sum.neighbour_builds > 3);
    CHECK(sim.pairs()->compact == (std::string(compact) == "\"always\""));
    const auto& P = sim.particles();
    double bridges = 0;
    for (double b : P.field("bridges")) bridges += b;
    CHECK(bridges > 1000);
    return std::tuple{P.x, P.field("bridges"), P.field("dissipated_energy")};
  };
  for (int t : {1, 2}) {
    CAPTURE(t);
    CHECK(run("\"always\"", t) == run("\"never\"", t));
  }
}

TEST_CASE("compact list form: 'auto' chooses it from 100000 particles on") {
  // (the threshold of CellList::compact_from; docs/performance.md has the measurements behind it)
  for (int count : {99999, 100000}) {
    Simulation<3> sim(test::scene_from(compact_scene(count, 60.0, "\"auto\"")));
    sim.initialize();
    sim.evaluate(false, false);
    CAPTURE(count);
    CHECK(sim.pairs()->compact == (count >= 100000));
  }
}

TEST_CASE("compact list form through a checkpoint: the continued run is bit-identical") {
  // Reference: the uninterrupted run. The checkpoint holds the list in its compact form; the
  // continued run must use the very same pairs in the same order (with 2 x 2 pencils: the rows
  // of later builds grouped by the pencils of the sort before the checkpoint).
  for (const std::string pencils : {"neighbours.pencil_particles=16384", "neighbours.pencil_particles=150"}) {
    CAPTURE(pencils);
    auto scene = [&](int steps) {
      return test::scene_from(lj_melt_scene(6, "\"always\"", steps, 1, R"([output]
file = "compact-restart.h5"
checkpoint = "compact-restart.ckpt.h5"
checkpoint_every = 1000)"),
                              {pencils});
    };
    std::vector<Vec<3>> whole, continued;
    {
      Simulation<3> sim(scene(300));
      sim.initialize();
      RunOptions o;
      o.overwrite = true;
      sim.run(o);
      REQUIRE(sim.pairs()->compact);
      whole = sim.particles().x;
    }
    {
      Simulation<3> sim(scene(150));
      sim.initialize();
      RunOptions o;
      o.overwrite = true;
      REQUIRE(sim.run(o).last_checkpoint == "compact-restart.ckpt.h5");
    }
    {
      Simulation<3> sim(scene(300));
      sim.restore("compact-restart.ckpt.h5");
      REQUIRE(sim.pairs()->compact);
      CHECK(sim.run().first_step == 151);
      continued = sim.particles().x;
    }
    CHECK(whole == continued);
  }
}

TEST_CASE("compact list form: a checkpoint of the earlier form (differences) is read as the same pairs") {
  // Checkpoints written before the compact form became offsets from a base (no "code_form"
  // entry) hold each word as the difference from the previous partner, "previous" starting at
  // i in each part, with the same escape. Reference: that form written here from the list's
  // partners, independently of the plugin's encoder; loading it must give the same partners in
  // the same order (and so the same forces: the test of the two forms above).
  const std::size_t n = 80000;  // (differences beyond 16 bits in random order)
  const double L = std::cbrt(n / 0.8442);
  auto scene = test::scene_from(fmt::format(R"(
[box]
lengths = [{L}, {L}, {L}]
[neighbours]
plugin = "cell-list"
compact = "always"
[[force]]
plugin = "lennard-jones"
[run]
steps = 0
)",
                                            fmt::arg("L", L)));
  auto make = [&] { return make_finder(scene); };
  Box<3> box({L, L, L}, {true, true, true});
  Particles<3> P;
  Rng rng(23);
  place_randomly(P, n, L, rng);  // random order: escapes too
  SetupContext<3> ctx{P, box, rng, 0.005, {}};
  auto a = make();
  a->setup(ctx, 2.5);
  a->build(P, box);
  const PairList& la = a->pairs();
  REQUIRE(la.compact);
  StateArchive saved;
  a->save_state(saved);
  REQUIRE(saved.has("code_form"));
  // the earlier form of the same rows
  std::vector<std::uint64_t> words, offset(n + 1), image(n);
  std::size_t escapes = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::array<std::vector<std::uint32_t>, 2> part;
    la.partners(i, [&](std::uint32_t j, bool across) { part[across].push_back(j); });
    offset[i] = words.size();
    for (int k = 0; k < 2; ++k) {
      if (k == 1) image[i] = words.size();
      std::int64_t prev = static_cast<std::int64_t>(i);
      for (const std::uint32_t j : part[k]) {
        const std::int64_t d = static_cast<std::int64_t>(j) - prev;
        if (d >= -32767 && d <= 32767) {
          words.push_back(static_cast<std::uint16_t>(static_cast<std::int16_t>(d)));
        } else {
          words.insert(words.end(), {0x8000u, j & 0xFFFFu, j >> 16});
          ++escapes;
        }
        prev = j;
      }
    }
  }
  offset[n] = words.size();
  CHECK(escapes > 100);
  words.insert(words.end(), 8, 0);
  StateArchive legacy;
  for (const auto& [key, value] : saved.items())
    if (key != "code_form") legacy.set(key, value);
  legacy.put("code", words);
  legacy.put("offset", offset);
  legacy.put("image", image);
  auto b = make();
  b->setup(ctx, 2.5);
  b->load_state(legacy);
  const PairList& lb = b->pairs();
  CHECK_FALSE(lb.compact);  // read as the plain form; the next build chooses the form anew
  CHECK(lb.pairs() == la.pairs());
  bool same = true;
  for (std::size_t i = 0; i < n && same; ++i) {
    std::vector<std::pair<std::uint32_t, bool>> ra, rb;
    la.partners(i, [&](std::uint32_t j, bool across) { ra.emplace_back(j, across); });
    lb.partners(i, [&](std::uint32_t j, bool across) { rb.emplace_back(j, across); });
    same = ra == rb;
  }
  CHECK(same);
  // a form this version does not know, and a truncated list: errors, not a wrong list
  StateArchive future = saved;
  future.put_count("code_form", 3);
  auto c = make();
  c->setup(ctx, 2.5);
  CHECK_THROWS_WITH_AS(c->load_state(future), doctest::Contains("form 3"), std::runtime_error);
  StateArchive cut = legacy;
  cut.put("code", std::vector<std::uint64_t>(words.begin(), words.begin() + static_cast<std::ptrdiff_t>(words.size() / 2)));
  CHECK_THROWS_WITH_AS(c->load_state(cut), doctest::Contains("malformed"), std::runtime_error);
  StateArchive crossed = legacy;  // a row whose split lies beyond its end
  auto bad_image = image;
  bad_image[n / 2] = offset[n / 2 + 1] + 1;
  crossed.put("image", bad_image);
  CHECK_THROWS_WITH_AS(c->load_state(crossed), doctest::Contains("malformed"), std::runtime_error);
}

// Huge and dilute boxes that `validate` accepts: a 1e4 box with a few particles would ask for
// 1.2e12 cells of r/3, a 1e40 box, fcc at density 1e-100 and a 1e300 box for cells whose lengths
// squared overflow (CGAL, the Voronoi vertices). Run as physics.cell-list.huge-boxes, under an
// address-space limit and a timeout (the CMakeLists.txt beside this file).
namespace {
using PairIds = std::set<std::pair<std::int64_t, std::int64_t>>;

// The pairs closer than rc that the finder lists for the scene's particles moved to x (wrapped
// into the box by the evaluation); cells: the finder's cell count.
template <int D>
PairIds found_pairs(const std::string& scene, const std::string& finder, const std::vector<Vec<D>>& x, double rc,
                    std::size_t& cells) {
  Simulation<D> sim(test::scene_from(scene, {"neighbours.plugin=\"" + finder + "\""}));
  sim.initialize();
  auto& p = sim.particles();
  REQUIRE(p.size() == x.size());
  std::copy(x.begin(), x.end(), p.x.begin());
  sim.evaluate(false, false);
  cells = sim.pairs()->cells;
  std::vector<Vec<D>> at(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) at[static_cast<std::size_t>(p.id[i])] = p.x[i];
  PairIds within;
  for (const auto& [a, b] : listed(sim, p)) {
    const Vec<D> d = sim.box().displacement_exact(at[static_cast<std::size_t>(a)], at[static_cast<std::size_t>(b)]);
    if (dot<D>(d, d) < rc * rc) within.insert({a, b});
  }
  return within;
}

// The scene's initial positions with two pairs planted: one near the origin, one across the
// face x = 0 (at 1e40 the far particle rounds to the face itself and is wrapped to 0).
template <int D>
std::vector<Vec<D>> with_planted_pairs(const std::string& scene) {
  Simulation<D> sim(test::scene_from(scene));
  sim.initialize();
  std::vector<Vec<D>> x(sim.particles().x.begin(), sim.particles().x.end());
  REQUIRE(x.size() >= 4);
  for (int k = 0; k < D; ++k) x[0][k] = x[1][k] = x[2][k] = x[3][k] = 1.0;
  x[1][0] = 1.9;
  x[1][1] = 1.4;
  x[2][1] = x[3][1] = 3.0;
  x[2][0] = 0.2;
  x[3][0] = sim.box().length(0) - 0.3;
  return x;
}

// cell-list and brute-force find the same pairs (the planted ones among them: across the face
// only if x is periodic), within the cap.
template <int D>
void check_against_brute_force(const std::string& scene, bool periodic_x = true) {
  const auto x = with_planted_pairs<D>(scene);
  std::size_t cells = 0, unused = 0;
  const PairIds got = found_pairs<D>(scene, "cell-list", x, 2.5, cells);
  const PairIds want = found_pairs<D>(scene, "brute-force", x, 2.5, unused);
  CHECK(want.count({0, 1}) == 1);
  CHECK(want.count({2, 3}) == (periodic_x ? 1u : 0u));
  CHECK(got == want);
  CHECK(cells <= std::size_t{1} << 18);  // the cap's floor (plugins/neighbours/cell-list/README.md)
}

// (the scenes' finder, force and run)
const char* const lj_no_steps = R"(
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[run]
steps = 0
)";
std::string box_scene(int D, double L, bool periodic_x) {
  std::string lengths = fmt::format("{}, {}", L, 0.7 * L), periodic = periodic_x ? "true, true" : "false, true";
  if (D == 3) lengths += fmt::format(", {}", 1.3 * L), periodic += ", true";
  return fmt::format(R"(
[system]
dimension = {}
[box]
lengths = [{}]
periodic = [{}]
[[init]]
plugin = "random"
count = 30
)",
                     D, lengths, periodic) +
         lj_no_steps;
}
std::string dilute_lattice_scene(int D, double density) {
  return fmt::format(R"(
[system]
dimension = {}
[[init]]
plugin = "lattice"
lattice = "{}"
cells = [{}]
density = {}
)",
                     D, D == 3 ? "fcc" : "square", D == 3 ? "2, 2, 2" : "3, 3", density) +
         lj_no_steps;
}
}  // namespace

TEST_CASE("huge and dilute boxes: the pairs of brute-force, 2D and 3D") {
  for (double L : {1e4, 1e40, 1e300})
    for (bool periodic_x : {true, false}) {
      CAPTURE(L);
      CAPTURE(periodic_x);
      check_against_brute_force<3>(box_scene(3, L, periodic_x), periodic_x);
      check_against_brute_force<2>(box_scene(2, L, periodic_x), periodic_x);
    }
  check_against_brute_force<3>(dilute_lattice_scene(3, 1e-100));  // a box of 3.2e33
  check_against_brute_force<2>(dilute_lattice_scene(2, 1e-100));  // 3e50
}

TEST_CASE("huge and dilute boxes: colliding pairs, forces of all pairs after every step") {
  // Two particles meet head-on in a 1e4 box, across its face x = 0, and in a 1e40 box: the list
  // is rebuilt in the coarse grid (exact test and half-skin) and the forces are those of all
  // pairs (lj_forces_brute) after every step.
  for (const auto& [L, positions] : {std::pair<double, const char*>{1e4, "1, 1, 1, 4.3, 1, 1"},
                                     {1e4, "0.5, 5, 5, 9996.7, 5, 5"},
                                     {1e40, "1, 1, 1, 4.3, 1, 1"}}) {
    CAPTURE(L);
    CAPTURE(positions);
    const std::string velocities = std::string(positions).find("9996") != std::string::npos ? "-1, 0, 0, 1, 0, 0"
                                                                                             : "1, 0, 0, -1, 0, 0";
    for (const char* rebuild : {"exact", "half-skin"}) {
      CAPTURE(rebuild);
      const auto builds = check_forces_brute_every_step<3>(pair_scene(L, positions, velocities, 300),
                                                           {std::string("neighbours.rebuild=\"") + rebuild + "\""});
      CHECK(builds >= 2);
    }
  }
}
