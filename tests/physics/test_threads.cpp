// Threads and SIMD kernels (docs/performance.md): the Lennard-Jones forces, energy and virial
// with 1, 2 and 3 threads against the independent O(N^2) pair sum of tests/support/lj_reference.hpp (long double, exact minimum
// image), for systems large enough that the force loop and the cell-list build really split;
// the neighbour list of 2 threads equals that of 1 thread entry by entry; MD with a fixed thread
// count is bit-reproducible, and 1 and 2 threads differ only by summation order. The ctest
// physics.threads.portable runs the same with MODMD_NO_AVX512=1 (the portable kernels).
#include <doctest/doctest.h>

#include <cmath>
#include <optional>
#include <fmt/format.h>

#include "lj_reference.hpp"
#include "scene_helpers.hpp"

using namespace modmd;

namespace {

std::string scene(int dim, int count, int threads, int steps = 0, const char* balance = "fixed") {
  return fmt::format(R"(
[system]
dimension = {}
seed = 11
[[init]]
plugin = "lattice"
lattice = "{}"
cells = {}
density = 0.8
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.5
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
variant = "shifted"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "thermo"
every = 10
[run]
steps = {}
threads = {}
balance = "{}"
)",
                     dim, dim == 3 ? "fcc" : "hexagonal",
                     dim == 3 ? fmt::format("[{0}, {0}, {0}]", count) : fmt::format("[{0}, {0}]", count), steps,
                     threads, balance);
}

// Random displacements (the lattice alone has equal forces everywhere), and the periodic axes
// ('1') of `periodic` ("101": x and z periodic, y not).
template <int D>
void shake(Simulation<D>& sim, std::uint64_t seed, const std::string& periodic, double amplitude = 0.1) {
  auto& p = sim.particles();
  std::array<bool, D> per;
  for (int k = 0; k < D; ++k) per[k] = periodic[k] == '1';
  sim.box().set(sim.box().lengths(), per);
  Rng rng(seed);
  for (auto& x : p.x)
    for (int k = 0; k < D; ++k) x[k] += amplitude * (rng.uniform() - 0.5);
}

// balance "measured": the forces are evaluated 20 times first, so that the split has followed
// the threads' speeds away from the equal one (RowSplit); the last evaluation is checked.
template <int D>
void check_forces(int cells, const std::string& periodic, const char* balance = "fixed") {
  std::optional<test::LjReference<D>> ref;
  for (int threads : {1, 2, 3}) {
    Simulation<D> sim(test::scene_from(scene(D, cells, threads, 0, balance)));
    sim.initialize();
    shake(sim, 3, periodic);
    if (std::string(balance) == "measured")
      for (int k = 0; k < 20; ++k) sim.evaluate(false, false);
    const ForceResult r = sim.evaluate(true, true);
    const auto& p = sim.particles();
    REQUIRE(p.size() > 5000);  // above the sizes at which the loops split
    if (!ref) ref = test::lj_reference<D>(p, sim.box(), 2.5, true);  // the same positions for every count
    CAPTURE(D);
    CAPTURE(threads);
    CAPTURE(periodic);
    CAPTURE(balance);
    CHECK(r.energy == doctest::Approx(double(ref->energy)).epsilon(1e-12));
    CHECK(r.virial == doctest::Approx(double(ref->virial)).epsilon(1e-12));
    long double fmax = 0, err = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int k = 0; k < D; ++k) {
        fmax = std::max(fmax, std::fabs(ref->f[i][k]));
        err = std::max(err, std::fabs(ref->f[i][k] - p.f[i][k]));
      }
    CHECK(fmax > 0);
    CHECK(double(err / fmax) < 1e-12);
  }
}
}  // namespace

TEST_CASE("LJ forces with 1, 2, 3 threads equal an independent pair sum (3D, 2D, periodic or not)") {
  check_forces<3>(12, "111");  // 6912 atoms
  check_forces<3>(12, "101");
  check_forces<2>(60, "11");  // 7200 atoms
  check_forces<2>(60, "01");
}

TEST_CASE("LJ forces with balance = measured equal the pair sum too (the split moved by speed)") {
  check_forces<3>(12, "111", "measured");
  check_forces<2>(60, "01", "measured");
}

// The build's split follows the threads' measured speeds whatever [run] balance says (RowSplit
// always): from the second build on its ranges are not the equal ones, and the list must not
// change with them. Each round moves every particle by up to 0.25 (more than half the skin),
// so every evaluation builds anew.
TEST_CASE("the neighbour list of 2 threads is the list of 1 thread, entry by entry, build after build") {
  for (const char* per : {"111", "010"}) {
    Simulation<3> a(test::scene_from(scene(3, 12, 1)));
    Simulation<3> b(test::scene_from(scene(3, 12, 2)));
    a.initialize();
    b.initialize();
    for (int round = 0; round < 6; ++round) {
      CAPTURE(round);
      const std::uint64_t builds = b.pairs() ? b.pairs()->builds : 0;
      shake(a, 5 + round, per, 0.5);
      shake(b, 5 + round, per, 0.5);
      a.evaluate(false, false);
      b.evaluate(false, false);
      const PairList& la = *a.pairs();
      const PairList& lb = *b.pairs();
      CHECK(lb.builds == builds + 1);
      CHECK(la.pairs() > 100000);
      CHECK(la.offset == lb.offset);
      CHECK(la.image == lb.image);
      CHECK(la.j == lb.j);
      CHECK(la.compact == lb.compact);
      CHECK(la.code == lb.code);
    }
  }
}

TEST_CASE("MD: bit-reproducible for a fixed thread count, 1 and 2 threads agree to rounding") {
  auto run = [](int threads) {
    Simulation<3> sim(test::scene_from(scene(3, 12, threads, 200)));
    sim.initialize();
    const RunSummary s = sim.run();
    CHECK(s.threads == threads);
    return std::make_pair(sim.particles().x, s.last.at("total_energy"));
  };
  const auto [x2, e2] = run(2);
  const auto [x2b, e2b] = run(2);
  const auto [x1, e1] = run(1);
  CHECK(x2 == x2b);  // bitwise
  CHECK(e2 == e2b);
  double dmax = 0;
  for (std::size_t i = 0; i < x1.size(); ++i)
    for (int k = 0; k < 3; ++k) dmax = std::max(dmax, std::fabs(x1[i][k] - x2[i][k]));
  MESSAGE("max |x(1 thread) - x(2 threads)| after 200 steps: " << dmax);
  CHECK(dmax < 1e-8);  // summation order only (chaos amplifies it ~e^(lambda t), t = 1 here)
  CHECK(e1 == doctest::Approx(e2).epsilon(1e-10));
}

TEST_CASE("MD with balance = measured: 1 and 2 threads agree to rounding") {
  auto run = [](int threads, const char* balance) {
    Simulation<3> sim(test::scene_from(scene(3, 12, threads, 200, balance)));
    sim.initialize();
    const RunSummary s = sim.run();
    return std::make_pair(sim.particles().x, s.last.at("total_energy"));
  };
  const auto [x1, e1] = run(1, "fixed");
  const auto [x2, e2] = run(2, "measured");
  double dmax = 0;
  for (std::size_t i = 0; i < x1.size(); ++i)
    for (int k = 0; k < 3; ++k) dmax = std::max(dmax, std::fabs(x1[i][k] - x2[i][k]));
  MESSAGE("max |x(1 thread) - x(2 threads, measured)| after 200 steps: " << dmax);
  CHECK(dmax > 0);  // (the sums do differ in order)
  CHECK(dmax < 1e-8);
  CHECK(e1 == doctest::Approx(e2).epsilon(1e-10));
}
