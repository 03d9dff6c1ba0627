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

std::string scene(int dim, int count, int threads, int steps = 0) {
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
shift = true
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "thermo"
every = 10
[run]
steps = {}
threads = {}
)",
                     dim, dim == 3 ? "fcc" : "hexagonal",
                     dim == 3 ? fmt::format("[{0}, {0}, {0}]", count) : fmt::format("[{0}, {0}]", count), steps,
                     threads);
}

// Random displacements (the lattice alone has equal forces everywhere), and the periodic axes
// ('1') of `periodic` ("101": x and z periodic, y not).
template <int D>
void shake(Simulation<D>& sim, std::uint64_t seed, const std::string& periodic) {
  auto& p = sim.particles();
  std::array<bool, D> per;
  for (int k = 0; k < D; ++k) per[k] = periodic[k] == '1';
  sim.box().set(sim.box().lengths(), per);
  Rng rng(seed);
  for (auto& x : p.x)
    for (int k = 0; k < D; ++k) x[k] += 0.1 * (rng.uniform() - 0.5);
}

template <int D>
void check_forces(int cells, const std::string& periodic) {
  std::optional<test::LjReference<D>> ref;
  for (int threads : {1, 2, 3}) {
    Simulation<D> sim(test::scene_from(scene(D, cells, threads)));
    sim.initialize();
    shake(sim, 3, periodic);
    const ForceResult r = sim.evaluate(true, true);
    const auto& p = sim.particles();
    REQUIRE(p.size() > 5000);  // above the sizes at which the loops split
    if (!ref) ref = test::lj_reference<D>(p, sim.box(), 2.5, true);  // the same positions for every count
    CAPTURE(D);
    CAPTURE(threads);
    CAPTURE(periodic);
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

TEST_CASE("the neighbour list of 2 threads is the list of 1 thread, entry by entry") {
  for (const char* per : {"111", "010"}) {
    Simulation<3> a(test::scene_from(scene(3, 12, 1)));
    Simulation<3> b(test::scene_from(scene(3, 12, 2)));
    a.initialize();
    b.initialize();
    shake(a, 5, per);
    shake(b, 5, per);
    a.evaluate(false, false);
    b.evaluate(false, false);
    const PairList& la = *a.pairs();
    const PairList& lb = *b.pairs();
    CHECK(la.pairs() > 100000);
    CHECK(la.offset == lb.offset);
    CHECK(la.image == lb.image);
    CHECK(la.j == lb.j);
    CHECK(la.compact == lb.compact);
    CHECK(la.code == lb.code);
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
