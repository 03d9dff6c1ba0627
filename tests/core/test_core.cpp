// Core pieces against their definitions: minimum image and wrapping, optional fields, random
// streams, scene overrides and diagnostics, finite floats, reproducibility, compute-on-demand
// and the accepted-step history contract (probed from inside by test-only plugins).
#include <doctest/doctest.h>

#include <cmath>
#include <fmt/format.h>
#include <modmd/parallel.hpp>
#include <modmd/wait_policy.hpp>

#include "scene_helpers.hpp"

using namespace modmd;

TEST_CASE("minimum image equals round-to-nearest for |d| < 8L; wrap counts crossings") {
  Box<3> box({10.0, 7.0, 5.0}, {true, true, false});
  Rng rng(3);
  for (int n = 0; n < 100000; ++n) {
    Vec<3> d{rng.uniform(-79, 79), rng.uniform(-55, 55), rng.uniform(-39, 39)};
    Vec<3> e = d;
    box.minimum_image(d);
    CHECK(std::fabs(d[0]) <= 5.0 + 1e-12);
    CHECK(std::fabs(d[1]) <= 3.5 + 1e-12);
    CHECK(d[2] == e[2]);  // non-periodic axis untouched
    CHECK(std::fabs(std::remainder(d[0] - e[0], 10.0)) < 1e-9);
  }
  Vec<3> x{-0.5, 15.0, 2.0};
  IVec<3> img{};
  box.wrap(x, img);
  CHECK(x[0] == doctest::Approx(9.5));
  CHECK(x[1] == doctest::Approx(1.0));
  CHECK(img == IVec<3>{-1, 2, 0});
}

TEST_CASE("optional fields are allocated on request and survive reordering") {
  Particles<2> p;
  for (int i = 0; i < 5; ++i) p.add({double(i), 0.0});
  CHECK(!p.has_field(fields::radius));
  CHECK(!p.has_image());
  CHECK_THROWS(p.field(fields::radius));
  auto& r = p.enable_field(fields::radius);
  for (int i = 0; i < 5; ++i) r[std::size_t(i)] = 10.0 + i;
  p.reorder({4, 2, 0, 1, 3});
  CHECK(p.id == std::vector<std::int64_t>{4, 2, 0, 1, 3});
  CHECK(p.field(fields::radius)[0] == 14.0);
  CHECK(p.x[1][0] == 2.0);
}

TEST_CASE("random streams: reproducible, distinct per component") {
  Rng a = Rng::derive(42, "force[0]"), b = Rng::derive(42, "force[0]"), c = Rng::derive(42, "force[1]");
  bool differ = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a(), y = b(), z = c();
    CHECK(x == y);
    differ |= x != z;
  }
  CHECK(differ);
  double s = 0, s2 = 0;
  for (int i = 0; i < 200000; ++i) {
    const double g = a.normal();
    s += g, s2 += g * g;
  }
  CHECK(std::fabs(s / 200000) < 0.01);
  CHECK(std::fabs(s2 / 200000 - 1) < 0.01);
}

namespace {
const char* lj_scene = R"(
[system]
seed = 3
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.5
[neighbours]
plugin = "cell-list"
[[force]]
plugin = "lennard-jones"
[[force]]
plugin = "harmonic-trap"
k = 0.0
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[run]
steps = 100
)";
}

TEST_CASE("--set overrides: single entry, indexed entry, new section; defaults resolved") {
  Scene s = test::scene_from(lj_scene, {"integrator.dt=0.002", "force.1.k=2.5", "output.author=me"});
  CHECK(s.find(Kind::Integrator)->params.number("dt") == 0.002);
  CHECK(s.all(Kind::Force)[1]->params.number("k") == 2.5);
  CHECK(s.all(Kind::Force)[0]->params.string("variant") == "truncated");  // default filled in
  CHECK(s.settings.author == "me");
  CHECK(s.resolved_toml.find("k = 2.5") != std::string::npos);
  CHECK(s.resolved_toml.find("variant = 'truncated'") != std::string::npos);
  // ambiguous: two [[force]] entries
  try {
    test::scene_from(lj_scene, {"force.k=1"});
    FAIL("no error");
  } catch (const SceneError& e) {
    REQUIRE(e.diagnostics.size() == 1);
    CHECK(e.diagnostics[0].where == "--set force.k=1");
    CHECK(e.diagnostics[0].message.find("force.N.k") != std::string::npos);
  }
}

TEST_CASE("all problems are reported, each with line and column") {
  const std::string bad = R"([system]
dimension = 3
[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4]
[[force]]
plugin = "lennard-jones"
cutof = 2.5
[integrator]
plugin = "velocity-verlet"
dt = -1
[run]
steps = 10
)";
  try {
    test::scene_from(bad);
    FAIL("no error");
  } catch (const SceneError& e) {
    std::string all = e.what();
    INFO(all);
    CHECK(e.diagnostics.size() == 3);
    CHECK(all.find("<test scene>:6:9") != std::string::npos);   // cells: 2 entries, need 3
    CHECK(all.find("<test scene>:9:1") != std::string::npos);   // unknown key cutof
    CHECK(all.find("accepted keys: epsilon, sigma, cutoff") != std::string::npos);
    CHECK(all.find("<test scene>:12:6") != std::string::npos);  // dt out of range
  }
}

TEST_CASE("closest_match: a misspelling finds its name, a far-off or too short one nothing") {
  const std::vector<std::string> keys{"epsilon", "sigma", "cutoff", "variant", "tail_correction"};
  CHECK(closest_match("cutof", keys) == "cutoff");             // a deletion
  CHECK(closest_match("sigam", keys) == "sigma");              // a transposition: one edit
  CHECK(closest_match("Tail_Corection", keys) == "tail_correction");  // case is ignored
  CHECK(closest_match("varaint", keys) == "variant");
  CHECK_FALSE(closest_match("cut", keys));                     // three characters: one edit allowed, cutoff is three away
  CHECK_FALSE(closest_match("wobble", keys));
  CHECK_FALSE(closest_match("x", {"k"}));                      // one character: no room for a misspelling
  CHECK_FALSE(closest_match(std::string(1000, 'c'), keys));
  CHECK(closest_match("lenard-jones", {"harmonic-trap", "lennard-jones", "kepler"}) == "lennard-jones");
  CHECK(closest_match("neighbors", {"init", "neighbours", "force"}) == "neighbours");
}

TEST_CASE("runs are bit-reproducible; the seed changes them") {
  auto final_x = [](std::vector<std::string> ov) {
    Simulation<3> sim(test::scene_from(lj_scene, std::move(ov)));
    sim.initialize();
    sim.run();
    return sim.particles().x;
  };
  const auto a = final_x({}), b = final_x({}), c = final_x({"system.seed=4"});
  CHECK(a == b);
  CHECK(a != c);
}

namespace {
// Ten particles with the probe force and integrator (tests/core/plugins), sampled every 7 steps.
std::string probe_scene() {
  return fmt::format(R"(
[plugins]
path = ["{}"]
[box]
lengths = [5.0, 5.0, 5.0]
[[init]]
plugin = "random"
count = 10
[[force]]
plugin = "probe-force"
energy_every = 7
[integrator]
plugin = "probe-integrator"
[[analyzer]]
plugin = "thermo"
every = 7
[run]
steps = 50
)",
                     PROBE_DIR);
}
}  // namespace

TEST_CASE("energy is computed only on sampled steps; history commits once per accepted step") {
  const std::string probe = probe_scene();
  std::vector<std::pair<std::uint64_t, double>> pe;
  RunOptions opts;
  opts.on_scalar = [&](const std::string& n, std::uint64_t step, double, double v) {
    if (n == "potential_energy") pe.emplace_back(step, v);
  };
  Simulation<3> sim(test::scene_from(probe));
  sim.initialize();
  const RunSummary s = sim.run(opts);  // the probe throws on any violation
  CHECK(s.force_evaluations == 1 + 50 * 4);
  REQUIRE(pe.size() == 8);  // steps 0, 7, ..., 49
  for (std::size_t i = 0; i < pe.size(); ++i) {
    CHECK(pe[i].first == 7 * i);
    CHECK(pe[i].second == doctest::Approx(0.1));  // energy 1 from the probe / 10 particles
  }
  // The probe does detect a violation: sampling every 3 steps is not allowed by energy_every = 7.
  Simulation<3> bad(test::scene_from(probe, {"analyzer.every=3"}));
  bad.initialize();
  CHECK_THROWS_WITH_AS(bad.run(), doctest::Contains("unsampled step 3"), RunError);
}

TEST_CASE("float parameters are finite unless their spec allows infinity") {
  const std::string scene = probe_scene();
  auto error = [&](const std::string& set) {
    try {
      (void)load_scene_text(scene, "<t>", {set}, "");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const Scene ok = load_scene_text(scene, "<t>", {"force.horizon=inf"}, "");
  CHECK(std::isinf(ok.find(Kind::Force)->params.number("horizon")));
  CHECK(load_scene_text(ok.resolved_toml, "<resolved>", {}, "").find(Kind::Force)->params.number("horizon") > 1e308);
  CHECK_MESSAGE(error("force.horizon=-inf").find("'horizon' = -inf is out of range: allowed >= 0") != std::string::npos,
                error("force.horizon=-inf"));
  CHECK_MESSAGE(error("force.horizon=nan").find("'horizon' must be a number, got nan") != std::string::npos,
                error("force.horizon=nan"));
  CHECK_MESSAGE(error("integrator.dt=nan").find("'dt' must be finite, got nan") != std::string::npos,
                error("integrator.dt=nan"));
  CHECK_MESSAGE(error("integrator.dt=inf").find("[integrator] (probe-integrator): 'dt' must be finite, got inf") !=
                    std::string::npos,
                error("integrator.dt=inf"));
  CHECK_MESSAGE(error("box.lengths=[5, -inf, 5]").find("[box]: 'lengths' entries must be finite, got -inf") !=
                    std::string::npos,
                error("box.lengths=[5, -inf, 5]"));
}

// RowSplit (parallel.hpp) against its definition: with balance "fixed" the split is
// split_rows' (equal entries per thread) whatever was measured; with "measured" the shares
// follow the measured speeds (entries per second) as an exponential average, so that a thread
// twice as fast ends up with twice the rows' entries; no share falls below a fifth of the
// equal one; RowSplit(true) follows the speeds under "fixed" too.
TEST_CASE("RowSplit: fixed = split_rows; measured follows the threads' speeds") {
  std::vector<std::uint32_t> off(1001);
  for (std::size_t i = 0; i <= 1000; ++i) off[i] = static_cast<std::uint32_t>(9 * i);  // 9 entries a row: weight 10
  std::vector<std::size_t> want, got;
  const std::vector<double> entries{5000, 5000}, seconds{1.0, 2.0};  // thread 1 half as fast
  auto feed = [&](RowSplit& r, int rounds) {
    for (int k = 0; k < rounds; ++k) r.record(entries, seconds);
  };
  for (int T : {2, 3}) {
    RowSplit r;
    split_rows(off.data(), 1000, T, want);
    r.split(off.data(), 1000, T, got);
    CHECK(got == want);
    if (T == 2) {
      feed(r, 50);
      r.split(off.data(), 1000, T, got);
      CHECK(got == want);  // "fixed" ignores what was measured
      CHECK(got[1] == 500);
    }
  }
  {
    RowSplit r;
    r.set_measured(true);
    r.split(off.data(), 1000, 2, got);
    CHECK(got[1] == 500);  // nothing measured yet: equal shares
    feed(r, 1);
    CHECK(r.shares()[0] == doctest::Approx(0.8 * 0.5 + 0.2 * 2.0 / 3.0));  // one step of the average
    feed(r, 100);
    CHECK(r.shares()[0] == doctest::Approx(2.0 / 3.0).epsilon(1e-6));
    r.split(off.data(), 1000, 2, got);
    CHECK(got[1] == 667);  // rows weigh their entries plus one: 10 each, 2/3 of 10,000
    r.split_even(1200, 2, got);
    CHECK(got[1] == 800);
    for (int k = 0; k < 100; ++k) r.record(entries, {1.0, 1000.0});  // thread 1 nearly stopped
    CHECK(r.shares()[1] >= 0.2 / 2 - 1e-12);
    CHECK(r.shares()[0] + r.shares()[1] == doctest::Approx(1.0));
    r.record({5000, 0}, {1.0, 0.0});  // nothing measured for thread 1: the shares stay
    CHECK(r.shares()[1] >= 0.1 - 1e-12);
  }
  {
    RowSplit always(true);
    always.split_even(1000, 2, got);
    CHECK(got[1] == 500);
    feed(always, 100);
    always.split_even(1000, 2, got);
    CHECK(got[1] == 667);
  }
}

TEST_CASE("wait policy: threads sleep when the load average reaches half the usable cores") {
  // the rule of modmd/wait_policy.hpp, at its boundary
  CHECK_FALSE(modmd::wait_passively(0.0, 2));
  CHECK_FALSE(modmd::wait_passively(0.99, 2));
  CHECK(modmd::wait_passively(1.0, 2));
  CHECK(modmd::wait_passively(3.2, 2));
  CHECK_FALSE(modmd::wait_passively(7.9, 16));
  CHECK(modmd::wait_passively(8.0, 16));
  CHECK_FALSE(modmd::wait_passively(-1.0, 2));  // no load average: the runtime's default
  CHECK_FALSE(modmd::wait_passively(5.0, 0));   // no core count: the runtime's default
}
