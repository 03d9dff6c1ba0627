// Canonical sampling by the thermostat plugins on the LJ fluid at rho = 0.5, T = 1.5 (docs/thermostats.md).
// Reference (independent of the code): in the canonical ensemble the kinetic energy K of N_f
// quadratic degrees of freedom is Gamma distributed, so <K> = N_f T / 2 and
// var(K) = (2 / N_f) <K>^2 (Allen & Tildesley, 2nd ed., sec. 2.5). The test reports
// ratio = var(K) N_f / (2 <K>^2): 1 for canonical sampling. csvr, langevin and nose-hoover must
// give <T> within 1 % and the ratio within 10 % (long runs, N = 864); rescale and berendsen must
// miss the ratio (their K fluctuations are suppressed), which is why they are not canonical.
// The "smoke" cases run N = 256 for a short time with wider tolerances (default suite).
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
struct Result {
  double mean_T, ratio, conserved_drift;
  std::size_t samples;
};

// cells: fcc cells per axis (N = 4 cells^3); langevin changes the momentum, so N_f = 3 N there.
Result run(const std::string& thermostat, int cells, std::uint64_t steps, bool remove_com, std::uint64_t seed,
           const std::string& conserved = "") {
  const std::string scene = fmt::format(R"(
[system]
seed = {}
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [{}, {}, {}]
density = 0.5
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.5
[neighbours]
plugin = "cell-list"
skin = 0.3
[[force]]
plugin = "lennard-jones"
cutoff = 2.5
variant = "shifted"
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[thermostat]
{}
[[analyzer]]
plugin = "thermo"
every = 10
remove_com_dof = {}
[run]
steps = {}
)",
                                        seed, cells, cells, cells, thermostat, remove_com ? "true" : "false", steps);
  std::vector<double> T, c;
  const std::uint64_t skip = steps / 5;  // equilibration: the melting lattice
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t step, double, double v) {
    if (step < skip) return;
    if (name == "temperature") T.push_back(v);
    if (!conserved.empty() && name == conserved) c.push_back(v);
  };
  Simulation<3> sim(test::scene_from(scene));
  sim.initialize();
  sim.run(opts);
  double m = 0, m2 = 0;
  for (double t : T) m += t;
  m /= double(T.size());
  for (double t : T) m2 += (t - m) * (t - m);
  m2 /= double(T.size() - 1);
  const double n = 4.0 * cells * cells * cells;
  const double nf = 3.0 * (remove_com ? n - 1 : n);
  // T = 2K / N_f, so var(K) N_f / (2 <K>^2) = var(T) N_f / (2 <T>^2)
  const double drift = c.size() > 1 ? std::abs(c.back() - c.front()) : 0.0;
  return {m, m2 * nf / (2.0 * m * m), drift, T.size()};
}

void report(const char* name, const Result& r) {
  MESSAGE(fmt::format("{}: <T> = {:.4f} ({:+.2f} %), var(K) N_f / (2 <K>^2) = {:.3f}, {} samples, conserved drift {:.2e}",
                      name, r.mean_T, 100 * (r.mean_T / 1.5 - 1), r.ratio, r.samples, r.conserved_drift));
}

const char* kCsvr = "plugin = \"csvr\"\ntemperature = 1.5\ntau = 0.1";
const char* kLangevin = "plugin = \"langevin\"\ntemperature = 1.5\nfriction = 1.0";
const char* kNoseHoover = "plugin = \"nose-hoover\"\ntemperature = 1.5\ntau = 0.5\nchain = 3";
const char* kBerendsen = "plugin = \"berendsen\"\ntemperature = 1.5\ntau = 0.1";
const char* kRescale = "plugin = \"rescale\"\ntemperature = 1.5\nwindow = 100\ntolerance = 0.01";
}  // namespace

TEST_CASE("smoke: canonical thermostats, N = 256") {
  const std::uint64_t steps = 20000;
  const Result a = run(kCsvr, 4, steps, true, 1, "csvr_conserved");
  const Result b = run(kLangevin, 4, steps, false, 2, "langevin_conserved");
  const Result c = run(kNoseHoover, 4, steps, true, 3, "nose_hoover_conserved");
  report("csvr", a);
  report("langevin", b);
  report("nose-hoover", c);
  for (const Result& r : {a, b, c}) {
    CHECK(std::abs(r.mean_T / 1.5 - 1) < 0.03);
    CHECK(std::abs(r.ratio - 1) < 0.3);
  }
  // conserved effective/extended energies: drift per particle small against k T
  CHECK(a.conserved_drift < 0.02);
  CHECK(b.conserved_drift < 0.05);
  CHECK(c.conserved_drift < 0.02);
}

TEST_CASE("smoke: berendsen and rescale are not canonical, N = 256") {
  const Result b = run(kBerendsen, 4, 20000, true, 4);
  const Result r = run(kRescale, 4, 20000, true, 5);
  report("berendsen", b);
  report("rescale", r);
  CHECK(std::abs(b.mean_T / 1.5 - 1) < 0.03);  // it does reach the temperature ...
  CHECK(b.ratio < 0.7);                         // ... with suppressed fluctuations
  CHECK(std::abs(r.mean_T / 1.5 - 1) < 0.10);
  CHECK(r.ratio < 0.7);
}

TEST_CASE("long: canonical thermostats, N = 864") {
  const std::uint64_t steps = 200000;
  struct Case {
    const char* name;
    const char* toml;
    bool remove_com;
  };
  for (const Case& k : {Case{"csvr", kCsvr, true}, Case{"langevin", kLangevin, false},
                        Case{"nose-hoover", kNoseHoover, true}}) {
    const Result r = run(k.toml, 6, steps, k.remove_com, 11);
    report(k.name, r);
    CHECK(std::abs(r.mean_T / 1.5 - 1) < 0.01);
    CHECK(std::abs(r.ratio - 1) < 0.10);
  }
}

TEST_CASE("long: berendsen and rescale fail the variance test, N = 864") {
  for (const auto& [name, toml] : {std::pair{"berendsen", kBerendsen}, std::pair{"rescale", kRescale}}) {
    const Result r = run(toml, 6, 200000, true, 12);
    report(name, r);
    CHECK(std::abs(r.ratio - 1) > 0.10);
  }
}
