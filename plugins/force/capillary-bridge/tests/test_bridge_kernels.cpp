// capillary-bridge kernels: the AVX-512 kernel and the portable one, 1 and 2 threads,
// on a thermal, sheared system of N = 5832 grains with unequal radii, for both force models and
// both integrator kinds (velocity Verlet: the fused accept-and-compute pass only; omelyan4: also
// trial stages). Checked:
//  - a fixed thread count is bit-reproducible;
//  - 1 and 2 threads: the same bridges on every particle, dissipated energies, positions and
//    observables equal to rounding;
//  - the widest instruction-set build against the portable one: the portable run is this binary
//    again in a child process with MODMD_SIMD=portable (the registry reads it once per process);
//    the same bridges on every particle, the rest equal to rounding (every build decides
//    formation and rupture with the same floating-point operations, -ffp-contract=off, and
//    computes each pair's force alike; only the summation order over the lanes differs);
//  - in one process, at the final state: forces and virial of the steps that ask for nothing
//    per particle equal those of the steps that fill per-particle fields, to rounding.
// The ctest wetgranular.bridge-kernels.x86-64-v3 runs all of it with MODMD_SIMD=x86-64-v3.
#include <doctest/doctest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <modmd/registry.hpp>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
struct Variant {
  const char* model;
  const char* integrator;
};
const Variant kVariants[] = {{"harmonic", "velocity-verlet"}, {"constant", "omelyan4"}};

std::string scene(const Variant& v, int threads, int steps) {
  return fmt::format(R"(
[system]
dimension = 3
seed = 23
[[init]]
plugin = "lattice"
lattice = "sc"
cells = [18, 18, 18]
spacing = 2.0
[[init]]
plugin = "radii"
distribution = "uniform"
mean_radius = 1.0
width = 0.08
[[init]]
plugin = "maxwell-boltzmann"
temperature = 0.5
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "capillary-bridge"
model = "{}"
[[force]]
plugin = "sine-shear"
f0 = 0.4
[integrator]
plugin = "{}"
dt = 0.005
[[analyzer]]
plugin = "bridges"
every = 40
[[analyzer]]
plugin = "thermo"
every = 40
[run]
steps = {}
threads = {}
)",
                     v.model, v.integrator, steps, threads);
}

constexpr int kSteps = 300;

struct Outcome {
  std::vector<double> x, v, bridges, dissipated;
  std::vector<std::pair<std::string, double>> last;
  std::uint64_t builds = 0;
};

Outcome run(const Variant& var, int threads) {
  Simulation<3> sim(test::scene_from(scene(var, threads, kSteps)));
  sim.initialize();
  const RunSummary s = sim.run();
  REQUIRE(s.threads == threads);
  Outcome o;
  const auto& P = sim.particles();
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      o.x.push_back(P.x[i][k]);
      o.v.push_back(P.v[i][k]);
    }
  o.bridges = P.field("bridges");
  o.dissipated = P.field("dissipated_energy");
  for (const auto& [name, value] : s.last) o.last.emplace_back(name, value);
  o.builds = s.neighbour_builds;
  return o;
}

// The outcome as text (hex floats: exact), for the child process.
void write(const Outcome& o, const std::string& path) {
  std::ofstream f(path);
  auto vec = [&](const char* name, const std::vector<double>& a) {
    f << name << ' ' << a.size();
    for (double d : a) f << ' ' << fmt::format("{:a}", d);
    f << '\n';
  };
  vec("x", o.x);
  vec("v", o.v);
  vec("bridges", o.bridges);
  vec("dissipated", o.dissipated);
  f << "last " << o.last.size();
  for (const auto& [n, v] : o.last) f << ' ' << n << ' ' << fmt::format("{:a}", v);
  f << "\nbuilds " << o.builds << '\n';
}
Outcome read(const std::string& path) {
  std::ifstream f(path);
  Outcome o;
  auto vec = [&](std::vector<double>& a) {
    std::string name, s;
    std::size_t n = 0;
    f >> name >> n;
    a.resize(n);
    for (auto& d : a) {
      f >> s;
      d = std::strtod(s.c_str(), nullptr);
    }
  };
  vec(o.x);
  vec(o.v);
  vec(o.bridges);
  vec(o.dissipated);
  std::string name, s;
  std::size_t n = 0;
  f >> name >> n;
  for (std::size_t k = 0; k < n; ++k) {
    f >> name >> s;
    o.last.emplace_back(name, std::strtod(s.c_str(), nullptr));
  }
  f >> name >> o.builds;
  return o;
}

bool identical(const Outcome& a, const Outcome& b) {
  return a.x == b.x && a.v == b.v && a.bridges == b.bridges && a.dissipated == b.dissipated && a.last == b.last;
}

// Same bridges everywhere, the rest equal to rounding.
void check_close(const Outcome& a, const Outcome& b) {
  REQUIRE(a.x.size() == b.x.size());
  CHECK(a.bridges == b.bridges);
  double dx = 0, dv = 0, dd = 0, dmax = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) {
    dx = std::max(dx, std::fabs(a.x[i] - b.x[i]));
    dv = std::max(dv, std::fabs(a.v[i] - b.v[i]));
  }
  for (std::size_t i = 0; i < a.dissipated.size(); ++i) {
    dd = std::max(dd, std::fabs(a.dissipated[i] - b.dissipated[i]));
    dmax = std::max(dmax, std::fabs(a.dissipated[i]));
  }
  MESSAGE("max |dx| " << dx << ", max |dv| " << dv << ", max |d dissipated| " << dd << " (max " << dmax << ")");
  CHECK(dx < 1e-9);
  CHECK(dv < 1e-9);
  CHECK(dd <= 1e-9 * std::max(1.0, dmax));
  CHECK(a.builds == b.builds);
  REQUIRE(a.last.size() == b.last.size());
  for (std::size_t k = 0; k < a.last.size(); ++k) {
    CAPTURE(a.last[k].first);
    CHECK(a.last[k].first == b.last[k].first);
    CHECK(a.last[k].second == doctest::Approx(b.last[k].second).epsilon(1e-9).scale(1.0));
  }
}

const char* kChildEnv = "MODMD_TEST_BRIDGE_KERNEL_OUT";
}  // namespace

// The portable half of the comparison, run by the test below in a child process.
TEST_CASE("bridge kernels: child run (does nothing unless started by the comparison)") {
  const char* out = std::getenv(kChildEnv);
  if (!out) return;
  for (std::size_t k = 0; k < std::size(kVariants); ++k) write(run(kVariants[k], 1), fmt::format("{}.{}", out, k));
}

TEST_CASE("bridge kernels: fixed thread count bit-reproducible, 1 vs 2 threads and widest vs portable build equal") {
  if (std::getenv(kChildEnv)) return;
  const auto levels = simd_levels();
  MESSAGE("instruction-set build in this process: " << (levels.empty() ? std::string("portable") : levels.front()));
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("modmd-bridge-kernels-{}", ::getpid());
  std::filesystem::create_directories(dir);
  const std::string base = (dir / "portable").string();
  const std::string exe = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string cmd =
      fmt::format("MODMD_SIMD=portable {}='{}' '{}' --test-case='bridge kernels: child run*' > '{}.log' 2>&1", kChildEnv,
                  base, exe, base);
  const int rc = std::system(cmd.c_str());
  REQUIRE(rc == 0);
  for (std::size_t k = 0; k < std::size(kVariants); ++k) {
    const Variant& var = kVariants[k];
    const std::string model = var.model, integrator = var.integrator;
    CAPTURE(model);
    CAPTURE(integrator);
    const Outcome a1 = run(var, 1), b1 = run(var, 1), a2 = run(var, 2), b2 = run(var, 2);
    CHECK(identical(a1, b1));
    CHECK(identical(a2, b2));
    // the run is not trivial: bridges formed and ruptured (dissipation of both signs), rebuilds
    double bridges = 0, dpos = 0, dneg = 0;
    for (double b : a1.bridges) bridges += b;
    for (double d : a1.dissipated) (d > 0 ? dpos : dneg) += d;
    MESSAGE(model << ": bridges per particle " << bridges / static_cast<double>(a1.bridges.size())
                      << ", dissipated + " << dpos << " / " << dneg << ", list builds " << a1.builds);
    CHECK(bridges > static_cast<double>(a1.bridges.size()));
    CHECK(dpos > 0);
    CHECK(dneg < 0);
    CHECK(a1.builds > 3);
    MESSAGE("1 vs 2 threads");
    check_close(a1, a2);
    MESSAGE("this process vs the portable build (child process)");
    const Outcome p = read(fmt::format("{}.{}", base, k));
    check_close(a1, p);
    if (levels.empty()) CHECK(identical(a1, p));  // the same build: the same numbers
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("bridge kernels: forces and virial without per-particle fields equal those with them") {
  if (std::getenv(kChildEnv)) return;
  for (const Variant& var : kVariants)
    for (int threads : {1, 2}) {
      const std::string model = var.model;
      CAPTURE(model);
      CAPTURE(threads);
      Simulation<3> sim(test::scene_from(scene(var, threads, 200)));
      sim.initialize();
      sim.run();
      auto& P = sim.particles();
      // energy requested: the bridge_energy field is filled (the per-particle channel)
      const ForceResult ref = sim.evaluate(true, true);
      const std::vector<Vec<3>> fref = P.f;
      const ForceResult r = sim.evaluate(false, true);  // no per-particle fields
      const std::vector<Vec<3>> f = P.f;
      double df = 0, fmax = 0;
      for (std::size_t i = 0; i < f.size(); ++i)
        for (int k = 0; k < 3; ++k) {
          df = std::max(df, std::fabs(f[i][k] - fref[i][k]));
          fmax = std::max(fmax, std::fabs(fref[i][k]));
        }
      MESSAGE("max |dF| " << df << " (max |F| " << fmax << "), virial " << r.virial << " vs " << ref.virial);
      CHECK(fmax > 0.1);
      CHECK(df <= 1e-12 * fmax);
      CHECK(r.virial == doctest::Approx(ref.virial).epsilon(1e-12));
      // (the bridge energy comes along with the virial: the layer computes both or neither)
      CHECK(r.energy == doctest::Approx(ref.energy).epsilon(1e-12));
      CHECK(ref.energy != 0.0);
    }
}
