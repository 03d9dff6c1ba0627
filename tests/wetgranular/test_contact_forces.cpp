// Contact forces with pair history beside the neighbour list (beyond the thesis):
//  - hertz: F(delta) = (4/3) E* sqrt(R_eff) delta^(3/2) against the formula; an elastic head-on
//    collision has restitution 1 and lasts Hertz' t_c = 2 I (15/16)^(2/5) (m_eff^2 / (R_eff E*^2
//    v))^(1/5), I = int_0^1 dx / sqrt(1 - x^(5/2)) = sqrt(pi) Gamma(7/5) / Gamma(9/10) (2 I (15/16)^(2/5)
//    = 2.868); with Kuwabara-Kono damping e < 1 and K + U_el + dissipated is conserved;
//  - willett-bridge: F(s) against Willett et al. (2000) eq. 12 in the full-gap form
//    2 pi R gamma cos(theta) / (1 + 1.05 s sqrt(R/V) + 2.5 s^2 R/V), U_b against a numerical
//    integral of it, rupture at s_c = (1 + theta/2) V^(1/3), the kinetic energy lost at an escape
//    equals U_b(s_c), and a bridge carried across many list rebuilds, re-sorts and periodic wraps.
#include <doctest/doctest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
std::string out_file(const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("modmd-contact-{}", ::getpid());
  std::filesystem::create_directories(dir);
  return (dir / (tag + ".h5")).string();
}

struct Pair {
  double Ra = 1, Rb = 1, gap = 0, vrel = 0, vy = 0, dt = 1e-5;
  long long steps = 1;
  int every = 1;
  bool periodic = false;
  double L = 40, skin = 0.1;
  int sort_every = 0;
};

// Two unit masses on the x axis, particle 0 left, particle 1 right at surface gap `gap`, closing
// with relative speed vrel (> 0: approaching, < 0: separating), both moving with vy along y.
std::string pair_scene(const Pair& p, const std::string& force, const std::string& tag) {
  const double xa = 0.25 * p.L, xb = xa + p.Ra + p.Rb + p.gap;
  return fmt::format(R"(
[system]
dimension = 3
[box]
lengths = [{L}, {L}, {L}]
periodic = {per}
[[init]]
plugin = "particles"
positions = [{xa}, {c}, {c}, {xb}, {c}, {c}]
velocities = [{va}, {vy}, 0.0, {vb}, {vy}, 0.0]
radii = [{Ra}, {Rb}]
[neighbours]
plugin = "cell-list"
skin = {skin}
sort_every = {sort}
[[force]]
{force}
[integrator]
plugin = "velocity-verlet"
dt = {dt}
[[analyzer]]
plugin = "bridges"
every = {every}
[output]
file = "{file}"
trajectory_every = 0
[run]
steps = {steps}
)",
                     fmt::arg("L", p.L), fmt::arg("per", p.periodic ? "true" : "false"), fmt::arg("xa", xa),
                     fmt::arg("xb", xb), fmt::arg("c", 0.5 * p.L), fmt::arg("va", 0.5 * p.vrel),
                     fmt::arg("vb", -0.5 * p.vrel), fmt::arg("vy", p.vy), fmt::arg("Ra", p.Ra), fmt::arg("Rb", p.Rb),
                     fmt::arg("skin", p.skin), fmt::arg("sort", p.sort_every), fmt::arg("force", force),
                     fmt::arg("dt", p.dt), fmt::arg("every", p.every), fmt::arg("file", out_file(tag)),
                     fmt::arg("steps", p.steps));
}

double gap_of(const Particles<3>& P, const Box<3>& box, double S) {
  Vec<3> d;
  for (int a = 0; a < 3; ++a) d[a] = P.x[1][a] - P.x[0][a];
  box.minimum_image(d);
  return std::sqrt(dot<3>(d, d)) - S;
}
double kinetic(const Particles<3>& P) {
  double k = 0;
  for (std::size_t i = 0; i < P.size(); ++i) k += 0.5 * dot<3>(P.v[i], P.v[i]) / P.inv_mass[i];
  return k;
}
// relative velocity along the line of centres, positive = separating
double vsep(const Particles<3>& P) {
  Vec<3> d;
  for (int a = 0; a < 3; ++a) d[a] = P.x[1][a] - P.x[0][a];
  const double r = std::sqrt(dot<3>(d, d));
  double v = 0;
  for (int a = 0; a < 3; ++a) v += (P.v[1][a] - P.v[0][a]) * d[a] / r;
  return v;
}

// ---- Hertz ----------------------------------------------------------------------------------
double hertz_force(double E, double Ra, double Rb, double delta) {
  return 4.0 / 3.0 * E * std::sqrt(Ra * Rb / (Ra + Rb)) * std::pow(delta, 1.5);
}
double hertz_energy(double E, double Ra, double Rb, double delta) {
  return 8.0 / 15.0 * E * std::sqrt(Ra * Rb / (Ra + Rb)) * std::pow(delta, 2.5);
}
double hertz_tc(double meff, double Reff, double E, double v) {
  const double I = std::sqrt(std::numbers::pi) * std::tgamma(1.4) / std::tgamma(0.9);
  return 2.0 * I * std::pow(15.0 / 16.0, 0.4) * std::pow(meff * meff / (Reff * E * E * v), 0.2);
}

struct Collision {
  double e, tc, balance_max, balance_end, diss;
};
Collision hertz_collision(double Ra, double Rb, double E, double gamma, double v, double dt) {
  Pair p;
  p.Ra = Ra;
  p.Rb = Rb;
  p.gap = 0.2 * v * hertz_tc(0.5, Ra * Rb / (Ra + Rb), E, v);
  p.vrel = v;
  p.dt = dt;
  const double T = p.gap / v + 1.6 * hertz_tc(0.5, Ra * Rb / (Ra + Rb), E, v);
  p.steps = std::llround(T / dt);
  Simulation<3> sim(
      test::scene_from(pair_scene(p, fmt::format("plugin = \"hertz\"\nmodulus = {}\ndamping = {}", E, gamma), "hertz")));
  sim.initialize();
  Collision c{};
  long long contact_steps = 0;
  double e0 = NAN;
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t, double, double val) {
    if (name == "bridges_per_particle" && val > 0) ++contact_steps;
    if (name == "energy_balance") {
      if (std::isnan(e0)) e0 = val;
      c.balance_max = std::max(c.balance_max, std::fabs(val - e0) / e0);
      c.balance_end = std::fabs(val - e0) / e0;
    }
    if (name == "dissipated_energy") c.diss = val * 2.0;
  };
  sim.run(opts);
  c.e = vsep(sim.particles()) / v;
  c.tc = static_cast<double>(contact_steps) * dt;
  return c;
}
}  // namespace

TEST_CASE("hertz: force and energy against (4/3) E* sqrt(R_eff) delta^(3/2) at several overlaps") {
  const double E = 1000.0;
  for (auto [Ra, Rb] : {std::pair{1.0, 1.0}, std::pair{1.0, 0.5}}) {
    Pair p;
    p.Ra = Ra;
    p.Rb = Rb;
    Simulation<3> sim(test::scene_from(pair_scene(p, "plugin = \"hertz\"\nmodulus = 1000.0", "hertz-f")));
    sim.initialize();
    auto& P = sim.particles();
    const double x0 = P.x[0][0];
    for (double delta : {1e-4, 1e-3, 0.01, 0.05, 0.1, 0.0, -0.01}) {
      CAPTURE(Ra);
      CAPTURE(Rb);
      CAPTURE(delta);
      P.x[1][0] = x0 + Ra + Rb - delta;
      const ForceResult r = sim.evaluate(true, true);
      const double F = delta > 0 ? hertz_force(E, Ra, Rb, delta) : 0.0;
      const double U = delta > 0 ? hertz_energy(E, Ra, Rb, delta) : 0.0;
      CHECK(P.f[0][0] == doctest::Approx(-F).epsilon(1e-12));
      CHECK(P.f[1][0] == doctest::Approx(F).epsilon(1e-12));
      CHECK(P.f[0][1] == 0.0);
      CHECK(r.energy == doctest::Approx(U).epsilon(1e-12));
      CHECK(r.virial == doctest::Approx(F * (Ra + Rb - delta)).epsilon(1e-12));
      if (delta == 0.01) MESSAGE(fmt::format("R = {}, {}: F(0.01) = {:.10f}", Ra, Rb, P.f[1][0]));
    }
    // F = -dU/dr by central differences
    const double delta = 0.03, h = 1e-6;
    P.x[1][0] = x0 + Ra + Rb - delta + h;
    const double up = sim.evaluate(true, false).energy;
    P.x[1][0] = x0 + Ra + Rb - delta - h;
    const double um = sim.evaluate(true, false).energy;
    CHECK(-(up - um) / (2 * h) == doctest::Approx(hertz_force(E, Ra, Rb, delta)).epsilon(1e-7));
  }
}

TEST_CASE("hertz: elastic head-on collision, restitution 1 and Hertz' contact time; damped: e < 1, energy booked") {
  const double E = 1000.0, v = 1.0;
  for (auto [Ra, Rb] : {std::pair{1.0, 1.0}, std::pair{1.0, 0.5}}) {
    CAPTURE(Ra);
    CAPTURE(Rb);
    const double Reff = Ra * Rb / (Ra + Rb), tc = hertz_tc(0.5, Reff, E, v);
    const double dt = tc / 3777.7;  // not commensurate with t_c
    const Collision el = hertz_collision(Ra, Rb, E, 0.0, v, dt);
    MESSAGE(fmt::format("R = {}, {}: elastic e = {:.8f}, contact {:.6f} vs t_c {:.6f} (rel {:.2e}), "
                        "max |dE|/E {:.2e}",
                        Ra, Rb, el.e, el.tc, tc, (el.tc - tc) / tc, el.balance_max));
    CHECK(std::fabs(el.e - 1.0) < 1e-4);
    CHECK(std::fabs(el.tc - tc) / tc < 0.01);
    CHECK(std::fabs(tc / std::pow(0.25 / (Reff * E * E * v), 0.2) - 2.87) < 0.005);  // the quoted 2.87
    CHECK(el.balance_max < 1e-5);
    const Collision dm = hertz_collision(Ra, Rb, E, 20.0, v, dt);
    MESSAGE(fmt::format("R = {}, {}: damping 20: e = {:.6f}, dissipated {:.6f} of K0 = 0.25, "
                        "|dE|/E at the end {:.2e} (max during contact {:.2e})",
                        Ra, Rb, dm.e, dm.diss, dm.balance_end, dm.balance_max));
    CHECK(dm.e < 0.95);
    CHECK(dm.e > 0.2);
    CHECK(dm.diss == doctest::Approx(0.25 * (1 - dm.e * dm.e)).epsilon(1e-4));
    CHECK(dm.balance_end < 1e-5);
  }
}

// ---- Willett --------------------------------------------------------------------------------
namespace {
struct Willett {
  double V = 0.01, gamma = 0.5 / std::numbers::pi, theta = 0.0, E = 1000.0;
  std::string toml() const {
    return fmt::format("plugin = \"willett-bridge\"\nvolume = {}\nsurface_tension = {}\ncontact_angle = {}\nmodulus = {}",
                       V, gamma, theta, E);
  }
  double sc() const { return (1 + 0.5 * theta) * std::cbrt(V); }
  double Rd(double Ra, double Rb) const { return 2 * Ra * Rb / (Ra + Rb); }
  // eq. 12 written for the full gap s (S = s/2 in Willett's notation)
  double fcap(double Ra, double Rb, double s) const {
    const double R = Rd(Ra, Rb), A = 2 * std::numbers::pi * R * gamma * std::cos(theta);
    if (s <= 0) return A;
    const double x = s * std::sqrt(R / V);
    return A / (1 + 1.05 * x + 2.5 * x * x);
  }
  double ub(double Ra, double Rb, double s) const {  // Simpson, 20000 intervals
    if (s <= 0) return fcap(Ra, Rb, 0) * s;
    const int n = 20000;
    const double h = s / n;
    double sum = fcap(Ra, Rb, 0) + fcap(Ra, Rb, s);
    for (int k = 1; k < n; ++k) sum += (k % 2 ? 4.0 : 2.0) * fcap(Ra, Rb, k * h);
    return sum * h / 3.0;
  }
};
}  // namespace

TEST_CASE("willett-bridge: force and stored energy against Willett's closed form, nothing beyond s_c") {
  for (double theta : {0.0, 0.5}) {
    Willett w;
    w.theta = theta;
    for (auto [Ra, Rb] : {std::pair{1.0, 1.0}, std::pair{1.0, 0.5}}) {
      CAPTURE(theta);
      CAPTURE(Ra);
      CAPTURE(Rb);
      Pair p;  // touching at rest: the bridge forms at the first force evaluation
      p.gap = -1e-9;
      p.Ra = Ra;
      p.Rb = Rb;
      p.steps = 1;
      p.dt = 1e-9;
      Simulation<3> sim(test::scene_from(pair_scene(p, w.toml(), "willett-f")));
      sim.initialize();
      sim.run();
      auto& P = sim.particles();
      const double x0 = P.x[0][0], S = Ra + Rb, sc = w.sc();
      CHECK(P.field("bridges")[0] == 1.0);
      for (double s : {-0.01, -1e-3, 0.0, 1e-3, 0.02, 0.05, 0.1, 0.5 * sc, 0.99 * sc, 1.01 * sc}) {
        CAPTURE(s);
        P.x[1][0] = x0 + S + s;
        const ForceResult r = sim.evaluate(true, false);
        const double core = s < 0 ? hertz_force(w.E, Ra, Rb, -s) : 0.0;
        const double F = s <= sc ? core - w.fcap(Ra, Rb, s) : 0.0;
        const double U = s <= sc ? w.ub(Ra, Rb, s) + (s < 0 ? hertz_energy(w.E, Ra, Rb, -s) : 0.0) : 0.0;
        CHECK(P.f[1][0] == doctest::Approx(F).epsilon(1e-12));
        CHECK(P.f[0][0] == doctest::Approx(-F).epsilon(1e-12));
        CHECK(r.energy == doctest::Approx(U).epsilon(1e-10));
      }
      MESSAGE(fmt::format("theta = {}, R = {}, {}: s_c = {:.6f}, F(0) = {:.6f}, F(s_c/2) = {:.6f}, U_b(s_c) = {:.8f}",
                          theta, Ra, Rb, sc, w.fcap(Ra, Rb, 0), w.fcap(Ra, Rb, 0.5 * sc), w.ub(Ra, Rb, sc)));
    }
  }
}

TEST_CASE("willett-bridge: rupture at s_c, the kinetic energy lost at an escape is U_b(s_c); bound below") {
  Willett w;
  w.theta = 0.3;
  for (auto [Ra, Rb] : {std::pair{1.0, 1.0}, std::pair{1.0, 0.5}}) {
    CAPTURE(Ra);
    CAPTURE(Rb);
    const double S = Ra + Rb, sc = w.sc(), usc = w.ub(Ra, Rb, sc);
    const double vesc = std::sqrt(2.0 * usc / 0.5);
    Pair p;  // at contact, separating: the bridge forms at s = -1e-9 (U_b ~ -1e-9) and is stretched
    p.gap = -1e-9;
    p.Ra = Ra;
    p.Rb = Rb;
    p.vrel = -1.5 * vesc;
    p.dt = 5e-5;
    p.steps = std::llround(1.5 * sc / vesc / p.dt);
    Simulation<3> sim(test::scene_from(pair_scene(p, w.toml(), "willett-esc")));
    sim.initialize();
    double last_bonded = -1, first_free = -1;
    RunOptions opts;
    opts.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) {
      if (name != "bridges_per_particle") return;
      const double s = gap_of(sim.particles(), sim.box(), S);
      if (v > 0) last_bonded = s;
      if (v == 0 && first_free < 0) first_free = s;
    };
    const double k0 = 0.25 * p.vrel * p.vrel;
    const RunSummary sum = sim.run(opts);
    const double lost = k0 - kinetic(sim.particles());
    MESSAGE(fmt::format("R = {}, {}: s_c = {:.6f}; last bonded gap {:.6f}, first free {:.6f}; K lost {:.8f}, "
                        "U_b(s_c) {:.8f}, relative {:.2e}; dissipated {:.8f}",
                        Ra, Rb, sc, last_bonded, first_free, lost, usc, std::fabs(lost - usc) / usc,
                        2 * sum.last.at("dissipated_energy")));
    CHECK(last_bonded <= sc);
    CHECK(first_free > sc);
    CHECK(first_free - sc < 1.5 * vesc * p.dt);
    CHECK(std::fabs(lost - usc) / usc < 1e-4);
    CHECK(2 * sum.last.at("dissipated_energy") == doctest::Approx(usc).epsilon(1e-4));
    // below the escape speed: bound, K + U conserved
    Pair q = p;
    q.vrel = -0.8 * vesc;
    q.dt = 2e-4;
    q.steps = 15000;
    q.every = 100;
    Simulation<3> bound(test::scene_from(pair_scene(q, w.toml(), "willett-bound")));
    bound.initialize();
    double e0 = NAN, dev = 0, bmin = 1;
    RunOptions o2;
    o2.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) {
      if (name == "bridges_per_particle") bmin = std::min(bmin, v);
      if (name == "energy_balance") {
        if (std::isnan(e0)) e0 = v;
        dev = std::max(dev, std::fabs(v - e0) / e0);
      }
    };
    bound.run(o2);
    MESSAGE(fmt::format("bound: min bridges/particle {}, max |dE|/E {:.2e}", bmin, dev));
    CHECK(bmin == 1.0);
    CHECK(dev < 1e-4);
  }
}

TEST_CASE("willett-bridge: a bridge keeps through list rebuilds, re-sorts and periodic wraps") {
  Willett w;
  Pair p;
  p.Ra = 1.0;
  p.Rb = 0.7;
  p.gap = -1e-9;
  const double usc = w.ub(p.Ra, p.Rb, w.sc());
  p.vrel = -0.95 * std::sqrt(2.0 * usc / 0.5);  // bound, stretched to U_b = 0.9 U_b(s_c)
  p.vy = 3.0;                                  // the pair travels across the periodic box
  p.periodic = true;
  p.L = 10.0;
  p.skin = 0.05;
  p.sort_every = 7;
  p.dt = 1e-3;
  p.steps = 10000;
  p.every = 10;
  Simulation<3> sim(test::scene_from(pair_scene(p, w.toml(), "willett-rebuild")));
  sim.initialize();
  double bmin = 1, bmax = 0, e0 = NAN, dev = 0, smax = -1;
  RunOptions opts;
  opts.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) {
    if (name == "bridges_per_particle") {
      bmin = std::min(bmin, v);
      bmax = std::max(bmax, v);
      smax = std::max(smax, gap_of(sim.particles(), sim.box(), p.Ra + p.Rb));
    }
    if (name == "energy_balance") {
      if (std::isnan(e0)) e0 = v;
      dev = std::max(dev, std::fabs(v - e0) / e0);
    }
  };
  const RunSummary s = sim.run(opts);
  MESSAGE(fmt::format("{} list builds over {} steps; bridges/particle in [{}, {}]; largest gap {:.4f} (s_c {:.4f}); "
                      "max |dE|/E {:.2e}; dissipated {:.3e}",
                      s.neighbour_builds, s.steps, bmin, bmax, smax, w.sc(), dev, s.last.at("dissipated_energy")));
  CHECK(s.neighbour_builds > 100);
  CHECK(smax > 0.25 * w.sc());  // the bridge was stretched, not just touching
  CHECK(bmin == 1.0);
  CHECK(bmax == 1.0);
  CHECK(std::fabs(s.last.at("dissipated_energy")) < 1e-8);  // only the formation at s = -1e-9
  CHECK(dev < 1e-3);
}
