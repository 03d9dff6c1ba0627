// The msd analyzer (docs/granular-observables.md): free ballistic particles (x = v t exactly:
// msd = <v^2> t^2, <|dx|> = <|v|> t, and the least-squares slope of c t^2 over equally spaced
// points symmetric in [a, b] is c (a + b)); free Langevin particles: D = T / (m gamma)
// (Einstein), within a stated statistical error; its state through save/load, re-sorting and
// checkpoints.
#include "granular_helpers.hpp"

using namespace modmd;
using namespace granular_test;

namespace {
template <int D>
std::string ballistic_scene(const std::string& msd_keys) {
  return fmt::format(R"(
[system]
dimension = {}
seed = 5
[box]
lengths = {}
[[init]]
plugin = "random"
count = 300
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
# a pair force that is exactly zero at these distances, so that the brute-force finder rebuilds
# (and the pipeline wraps the positions, counting images) before every evaluation
[neighbours]
plugin = "brute-force"
[[force]]
plugin = "lennard-jones"
epsilon = 1e-300
cutoff = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.005
[[analyzer]]
plugin = "msd"
every = 50
{}
[run]
steps = 1000
)",
                     D, D == 3 ? "[8.0, 8.0, 8.0]" : "[8.0, 8.0]", msd_keys);
}

template <int D>
void check_ballistic(const std::string& keys, double t0) {
  Loaded<D> l(ballistic_scene<D>(keys));
  const int flow = D - 1;  // default flow axis: z in 3D, y in 2D
  double v2 = 0, va = 0, v2t = 0, vat = 0;
  const auto& V = l.p().v;
  for (const auto& v : V) {
    const double a = dot<D>(v, v), f = v[flow] * v[flow];
    v2 += a, va += std::sqrt(a), v2t += a - f, vat += std::sqrt(a - f);
  }
  const double n = double(V.size());
  v2 /= n, va /= n, v2t /= n, vat /= n;
  l.run();
  int maximage = 0;
  for (const auto& im : l.p().image)
    for (int k = 0; k < D; ++k) maximage = std::max(maximage, std::abs(im[k]));
  CHECK(maximage >= 1);  // the particles crossed the box: the unwrapping is exercised
  const auto& msd = l.series.at("msd");
  REQUIRE(msd.size() == std::size_t(std::llround((5.0 - t0) / 0.25)) + 1);
  for (std::size_t k = 0; k < msd.size(); ++k) {
    const double t = msd[k].first - t0;
    INFO("t = " << t);
    CHECK(msd[k].second == doctest::Approx(v2 * t * t).epsilon(1e-9).scale(1e-12));
    CHECK(l.series.at("mean_abs_displacement")[k].second == doctest::Approx(va * t).epsilon(1e-9).scale(1e-12));
    CHECK(l.series.at("msd_transverse")[k].second == doctest::Approx(v2t * t * t).epsilon(1e-9).scale(1e-12));
    CHECK(l.series.at("mean_abs_displacement_transverse")[k].second ==
          doctest::Approx(vat * t).epsilon(1e-9).scale(1e-12));
  }
  // fit window [T/2, T] with T = 5 - t0, sample points symmetric in it: slope of c t^2 = c * 1.5 T
  const double T = 5.0 - t0, slope = 1.5 * T;
  const double c3 = 4 / kPi, c2 = kPi / 4, c1 = 1 / kPi;  // c_d of <|dx|>^2 = 4 c_d D t
  const double cd = D == 3 ? c3 : c2, cdt = D == 3 ? c2 : c1;
  CHECK(l.last("diffusion_msd") == doctest::Approx(v2 * slope / (2 * D)).epsilon(1e-9));
  CHECK(l.last("diffusion_abs") == doctest::Approx(va * va * slope / (4 * cd)).epsilon(1e-9));
  CHECK(l.last("diffusion_msd_transverse") == doctest::Approx(v2t * slope / (2 * (D - 1))).epsilon(1e-9));
  CHECK(l.last("diffusion_abs_transverse") == doctest::Approx(vat * vat * slope / (4 * cdt)).epsilon(1e-9));
}
}  // namespace

TEST_CASE("msd: ballistic free particles, msd = <v^2> t^2 exactly (3D, 2D, start step)") {
  SUBCASE("3D") { check_ballistic<3>("", 0.0); }
  SUBCASE("2D") { check_ballistic<2>("", 0.0); }
  SUBCASE("3D from step 200") { check_ballistic<3>("start = 200", 1.0); }
}

namespace {
struct Diffusion {
  double msd, abs, msd_t, abs_t;
};
// Free particles under the langevin thermostat (T = 1, gamma = 1, m = 1): D = T / (m gamma) = 1.
// Exact msd: 2 d D (t - tau (1 - exp(-t / tau))), tau = 1 / gamma: linear with slope 2 d D on
// the fit window (t >= 50 tau) up to exp(-50).
template <int D>
Diffusion brownian(int n, int steps, std::uint64_t seed) {
  Loaded<D> l(fmt::format(R"(
[system]
dimension = {}
seed = {}
[box]
lengths = {}
[[init]]
plugin = "random"
count = {}
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.01
[thermostat]
plugin = "langevin"
temperature = 1.0
friction = 1.0
[[analyzer]]
plugin = "msd"
every = 100
[run]
steps = {}
)",
                          D, seed, D == 3 ? "[20.0, 20.0, 20.0]" : "[50.0, 50.0]", n, steps));
  l.run();
  return {l.last("diffusion_msd"), l.last("diffusion_abs"), l.last("diffusion_msd_transverse"),
          l.last("diffusion_abs_transverse")};
}

// Tolerance: 5 statistical standard errors, sigma(D) / D = k / sqrt(d N) for d N independent
// Brownian components. <dx^2> estimator: k = 2.66 from the Gaussian covariance of W(t)^2,
// cov(x_j^2, x_k^2) = 2 (2 D min(t_j, t_k))^2, for the least-squares slope over the 51 samples on
// [T/2, T]; <|dx|> estimator: k = 3.2, measured (the "msd calibrate" case, 20 runs of N = 500:
// 2.9 - 3.2; 2.55 - 2.95 for the <dx^2> one, consistent with 2.66).
void check_diffusion(const Diffusion& r, int dim, int n, const char* what) {
  const double se = 1 / std::sqrt(double(dim * n)), se_t = 1 / std::sqrt(double((dim - 1) * n));
  const double tol = 5 * 2.66 * se, tol_abs = 5 * 3.2 * se, tol_t = 5 * 2.66 * se_t, tol_abs_t = 5 * 3.2 * se_t;
  MESSAGE(fmt::format("{}: D from <dx^2> {:.4f}, from <|dx|> {:.4f}, transverse {:.4f} / {:.4f} (reference 1, "
                      "tolerances {:.3f} {:.3f} {:.3f} {:.3f})",
                      what, r.msd, r.abs, r.msd_t, r.abs_t, tol, tol_abs, tol_t, tol_abs_t));
  CHECK(std::abs(r.msd - 1) < tol);
  CHECK(std::abs(r.abs - 1) < tol_abs);
  CHECK(std::abs(r.msd_t - 1) < tol_t);
  CHECK(std::abs(r.abs_t - 1) < tol_abs_t);
}
}  // namespace

TEST_CASE("msd: brownian (langevin) free particles, D = T / (m gamma) = 1, 3D and 2D") {
  check_diffusion(brownian<3>(4000, 10000, 1), 3, 4000, "3D N = 4000, t = 100");
  check_diffusion(brownian<2>(4000, 10000, 2), 2, 4000, "2D N = 4000, t = 100");
}

TEST_CASE("msd long: brownian free particles, N = 40000, t = 200") {
  check_diffusion(brownian<3>(40000, 20000, 3), 3, 40000, "3D N = 40000, t = 200");
  check_diffusion(brownian<2>(40000, 20000, 4), 2, 40000, "2D N = 40000, t = 200");
}

// The analyzer object itself, through its manifest: sampling a random walk with a state
// save/load in the middle and re-sorted particles afterwards gives exactly the observables of
// the uninterrupted analyzer (sums run in id order, so the re-sort does not even change rounding).
namespace {
struct Recorder : ObservableSink {
  std::vector<std::pair<std::string, double>> v;
  void scalar(const std::string& name, double value, const std::string&) override { v.push_back({name, value}); }
  void vector(const std::string&, std::span<const double>, const std::string&) override {}
};
}  // namespace

TEST_CASE("msd: state save/load and re-sorting reproduce the uninterrupted analyzer") {
  const Scene sc = test::scene_from(R"(
[box]
lengths = [5.0, 5.0, 5.0]
[[init]]
plugin = "random"
count = 1
[[analyzer]]
plugin = "msd"
every = 1
fit_from = 0.3
[run]
steps = 0
)");
  const ComponentSpec* spec = sc.find(Kind::Analyzer);
  REQUIRE(spec);
  auto make = [&] {
    Component* c = spec->plugin->manifest->make3(spec->params);
    auto* a = dynamic_cast<Analyzer<3>*>(c);
    REQUIRE(a);
    return std::unique_ptr<Analyzer<3>>(a);
  };
  const std::size_t n = 200;
  const int steps = 40, cut = 20;
  Box<3> box({5.0, 5.0, 5.0}, {true, true, true});
  // displacements by id and step
  Rng rng(9);
  std::vector<std::vector<Vec<3>>> disp(steps + 1, std::vector<Vec<3>>(n));
  for (auto& s : disp)
    for (auto& d : s) d = {0.4 * rng.normal(), 0.4 * rng.normal(), 0.4 * rng.normal() + 0.1};
  auto fresh = [&] {
    Particles<3> P;
    Rng r0(10);
    for (std::size_t i = 0; i < n; ++i) P.add({5 * r0.uniform(), 5 * r0.uniform(), 5 * r0.uniform()});
    P.enable_image();
    return P;
  };
  auto advance = [&](Particles<3>& P, int s) {
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) P.x[i][k] += disp[s][static_cast<std::size_t>(P.id[i])][k];
    if (s % 3 == 0)
      for (std::size_t i = 0; i < n; ++i) box.wrap(P.x[i], P.image[i]);
  };
  const ForceResult pot;
  const std::vector<const Force<3>*> forces;
  auto sample = [&](Analyzer<3>& a, Particles<3>& P, int s, Recorder& out) {
    SampleContext<3> ctx{P, box, static_cast<std::uint64_t>(s), 0.1 * s, pot, forces};
    a.sample(ctx, out);
  };
  // uninterrupted
  Recorder ra;
  {
    auto a = make();
    Particles<3> P = fresh();
    for (int s = 0; s <= steps; ++s) {
      if (s > 0) advance(P, s);
      sample(*a, P, s, ra);
    }
    a->finish(ra);
  }
  // interrupted at `cut`, restored into a new object, particles re-sorted twice afterwards
  Recorder rb, rc;
  StateArchive arch;
  Particles<3> P = fresh();
  {
    auto b = make();
    for (int s = 0; s <= cut; ++s) {
      if (s > 0) advance(P, s);
      sample(*b, P, s, rb);
    }
    b->save_state(arch);
  }
  auto c = make();
  c->load_state(arch);
  sample(*c, P, cut, rc);  // the restart step once more: no new sample
  CHECK(rc.v.empty());
  Rng shuffle(11);
  for (int s = cut + 1; s <= steps; ++s) {
    if (s == 25 || s == 33) {
      std::vector<std::uint32_t> order(n);
      std::iota(order.begin(), order.end(), 0u);
      for (std::size_t i = n - 1; i > 0; --i) std::swap(order[i], order[static_cast<std::size_t>(shuffle.uniform() * double(i + 1))]);
      P.reorder(order);
    }
    advance(P, s);
    sample(*c, P, s, rc);
  }
  c->finish(rc);
  // ra = rb + rc, exactly
  REQUIRE(ra.v.size() == rb.v.size() + rc.v.size());
  for (std::size_t k = 0; k < rc.v.size(); ++k) {
    const auto& want = ra.v[rb.v.size() + k];
    INFO(want.first << " entry " << k);
    CHECK(rc.v[k].first == want.first);
    CHECK(rc.v[k].second == want.second);
  }
  CHECK(ra.v.back().first == "diffusion_abs_transverse");
  CHECK(std::isfinite(ra.v.back().second));
}

// Calibration of the statistical error of the fitted D (run by hand: --no-skip): the spread of
// 20 independent runs gives k in sigma(D) / D = k / sqrt(d N).
TEST_CASE("msd calibrate: spread of the fitted D over independent runs" * doctest::skip()) {
  const int runs = 20, n = 500;
  std::vector<double> a3, b3, c3, d3, a2, b2, c2, d2;
  for (int r = 0; r < runs; ++r) {
    const Diffusion x = brownian<3>(n, 10000, 100 + r), y = brownian<2>(n, 10000, 200 + r);
    a3.push_back(x.msd), b3.push_back(x.abs), c3.push_back(x.msd_t), d3.push_back(x.abs_t);
    a2.push_back(y.msd), b2.push_back(y.abs), c2.push_back(y.msd_t), d2.push_back(y.abs_t);
  }
  auto k = [&](const std::vector<double>& v, int d) {
    const Moments m = moments(v);
    return fmt::format("mean {:.4f} k {:.3f}", m.mean, std::sqrt(m.var * d * n));
  };
  MESSAGE(fmt::format("3D msd {} | abs {} | msd_t {} | abs_t {}", k(a3, 3), k(b3, 3), k(c3, 2), k(d3, 2)));
  MESSAGE(fmt::format("2D msd {} | abs {} | msd_t {} | abs_t {}", k(a2, 2), k(b2, 2), k(c2, 1), k(d2, 1)));
}


// Through the pipeline's checkpoints: a run of 2000 steps against 1000 steps, a checkpoint, and a
// restored run to 2000 (Simulation::restore). Langevin noise, drift removal, and a cell list that
// re-sorts the particles (so indices change between samples): every msd sample after the restart,
// the fitted coefficients and the drift-removal observables are bit-identical.
namespace {
std::string restart_scene(int steps) {
  return fmt::format(R"(
[system]
seed = 12
[box]
lengths = [12.0, 12.0, 12.0]
[[init]]
plugin = "random"
count = 800
[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.0
[neighbours]
plugin = "cell-list"
skin = 0.5
sort_every = 3
[[force]]
plugin = "lennard-jones"
epsilon = 1e-300
cutoff = 1.0
[integrator]
plugin = "velocity-verlet"
dt = 0.01
[[thermostat]]
plugin = "langevin"
temperature = 1.0
friction = 0.5
[[thermostat]]
plugin = "drift-removal"
every = 3
[[analyzer]]
plugin = "msd"
every = 50
fit_from = 0.3
[output]
checkpoint = "granular-msd.ckpt.h5"
checkpoint_every = 1000
[run]
steps = {}
)",
                     steps);
}
}  // namespace

TEST_CASE("msd: state through a checkpoint and Simulation::restore, with re-sorting") {
  using Rec = std::vector<std::tuple<std::string, std::uint64_t, double>>;
  auto opts = [](Rec& r) {
    RunOptions o;
    o.on_scalar = [&r](const std::string& name, std::uint64_t step, double, double v) { r.emplace_back(name, step, v); };
    return o;
  };
  Rec whole, first, second;
  {
    const Scene sc = test::scene_from(restart_scene(2000));
    Simulation<3> sim(sc);
    sim.initialize();
    sim.run(opts(whole));
  }
  {
    const Scene sc = test::scene_from(restart_scene(1000));
    Simulation<3> sim(sc);
    sim.initialize();
    const RunSummary s = sim.run(opts(first));
    REQUIRE(s.last_checkpoint == "granular-msd.ckpt.h5");
  }
  {
    const Scene sc = test::scene_from(restart_scene(2000));
    Simulation<3> sim(sc);
    sim.restore("granular-msd.ckpt.h5");
    const RunSummary s = sim.run(opts(second));
    CHECK(s.first_step == 1001);
  }
  Rec tail;
  for (const auto& e : whole)
    if (std::get<1>(e) > 1000) tail.push_back(e);
  REQUIRE(!second.empty());
  REQUIRE(tail.size() == second.size());
  std::size_t msd_samples = 0;
  for (std::size_t k = 0; k < tail.size(); ++k) {
    INFO(std::get<0>(tail[k]) << " at step " << std::get<1>(tail[k]));
    CHECK(std::get<0>(second[k]) == std::get<0>(tail[k]));
    CHECK(std::get<1>(second[k]) == std::get<1>(tail[k]));
    CHECK(std::get<2>(second[k]) == std::get<2>(tail[k]));
    msd_samples += std::get<0>(tail[k]) == "msd";
  }
  CHECK(msd_samples == 20);
  auto find = [&](const Rec& r, const std::string& name) {
    for (const auto& e : r)
      if (std::get<0>(e) == name) return std::get<2>(e);
    return std::nan("");
  };
  CHECK(std::isfinite(find(second, "diffusion_msd")));
  CHECK(find(second, "diffusion_abs_transverse") == find(whole, "diffusion_abs_transverse"));
  // the interrupted run's own fit (1000 steps) differs: the restored one really used the whole series
  CHECK(find(first, "diffusion_msd") != find(second, "diffusion_msd"));
}
