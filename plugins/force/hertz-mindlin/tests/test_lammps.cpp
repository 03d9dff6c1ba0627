// Two grains in an oblique, spinning impact against LAMMPS (Debian's `lmp`, 29 Sep 2021):
//  - hertz-mindlin against pair_style granular hertz/material ... damping tsuji tangential
//    mindlin NULL 1.0 mu (contact.hertz-mindlin),
//  - linear-spring-dashpot against pair_style gran/hooke/history (contact.linear-spring-dashpot),
// both with fix nve/sphere (velocity Verlet for v and omega, I = 2/5 m R^2). The grains have
// different radii and masses, initial spins, and slide on each other for part of the contact.
// Positions, velocities and angular velocities agree to round-off (relative 1e-9 of their scale)
// during the contact and after it, and with them the tangential restitution of the contact point.
#include <doctest/doctest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
const std::string kHere = MODMD_FRICTION_TESTS;  // this directory

struct Grain {
  std::array<double, 3> x, v, w;
  double R, m;
};
using State = std::array<Grain, 2>;

State initial() {
  const double R1 = 1.0, R2 = 0.8, y = 0.5, z = 0.2;
  const double x2 = 4.0 + std::sqrt((R1 + R2) * (R1 + R2) - y * y - z * z) + 0.04;  // 0.04 apart along x
  return {Grain{{4.0, 5.0, 5.0}, {1.0, 0.2, 0.0}, {0.5, -1.0, 2.0}, R1, 1.0},
          Grain{{x2, 5.0 + y, 5.0 + z}, {-1.0, 0.0, 0.1}, {0.0, 3.0, -1.0}, R2, 0.7}};
}
constexpr double kDt = 1e-4;
constexpr long kSteps = 1500;         // contact from about step 200 to 900
constexpr long kCompare[] = {300, 500, 700, 1500};  // in contact (sticking, sliding), after it

struct Model {
  std::string plugin, force_keys, contact_file;
  std::map<std::string, double> lammps_vars;
};
Model hertz_mindlin() {
  return {"hertz-mindlin",
          "youngs_modulus = 1.0e4\npoisson_ratio = 0.3\nrestitution = 0.6\nfriction = 0.3",
          kHere + "/contact.hertz-mindlin",
          {{"E", 1.0e4}, {"e", 0.6}, {"nu", 0.3}, {"mu", 0.3}}};
}
Model linear_spring_dashpot() {
  return {"linear-spring-dashpot",
          "kn = 2.0e3\nkt = 600.0\ngamma_n = 20.0\ngamma_t = 10.0\nfriction = 0.3",
          kHere + "/../../linear-spring-dashpot/tests/contact.linear-spring-dashpot",
          {{"kn", 2.0e3}, {"kt", 600.0}, {"gn", 20.0}, {"gt", 10.0}, {"mu", 0.3}}};
}

std::filesystem::path work_dir() {
  const auto dir = std::filesystem::temp_directory_path() / fmt::format("modmd-friction-lammps-{}", ::getpid());
  std::filesystem::create_directories(dir);
  return dir;
}

State run_modmd(const Model& m, long steps) {
  const State s = initial();
  const auto& [a, b] = s;
  const std::string toml = fmt::format(R"(
[system]
dimension = 3
[box]
lengths = [10.0, 10.0, 10.0]
periodic = false
[[init]]
plugin = "particles"
positions = [{}, {}, {}, {}, {}, {}]
velocities = [{}, {}, {}, {}, {}, {}]
radii = [{}, {}]
masses = [{}, {}]
[neighbours]
plugin = "brute-force"
[[force]]
plugin = "{}"
{}
[integrator]
plugin = "velocity-verlet"
dt = {}
[run]
steps = {}
)",
                                       a.x[0], a.x[1], a.x[2], b.x[0], b.x[1], b.x[2], a.v[0], a.v[1], a.v[2], b.v[0],
                                       b.v[1], b.v[2], a.R, b.R, a.m, b.m, m.plugin, m.force_keys, kDt, steps);
  Simulation<3> sim(test::scene_from(toml));
  sim.initialize();
  auto& P = sim.particles();
  auto& w = P.field(fields::angular_velocity);
  for (std::size_t i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k) w[3 * i + k] = s[i].w[k];
  sim.run();
  State out = s;
  for (std::size_t i = 0; i < 2; ++i) {
    const std::size_t p = P.id[0] == static_cast<std::int64_t>(i) ? 0 : 1;
    for (int k = 0; k < 3; ++k) {
      out[i].x[k] = P.x[p][k];
      out[i].v[k] = P.v[p][k];
      out[i].w[k] = w[3 * p + k];
    }
  }
  return out;
}

// LAMMPS' states at every step (dump of in.oblique).
std::map<long, State> run_lammps(const Model& m) {
  const State s = initial();
  const auto dump = work_dir() / (m.plugin + ".dump");
  std::ostringstream cmd;
  cmd.precision(17);
  cmd << "cd " << work_dir() << " && lmp -log none -screen none -in " << kHere << "/in.oblique";
  const char* axes = "xyz";
  for (std::size_t i = 0; i < 2; ++i) {
    const auto n = std::to_string(i + 1);
    for (int k = 0; k < 3; ++k) {
      cmd << " -var " << axes[k] << n << ' ' << s[i].x[k];
      cmd << " -var v" << n << axes[k] << ' ' << s[i].v[k];
      cmd << " -var w" << n << axes[k] << ' ' << s[i].w[k];
    }
    cmd << " -var r" << n << ' ' << s[i].R << " -var m" << n << ' ' << s[i].m;
  }
  for (const auto& [k, v] : m.lammps_vars) cmd << " -var " << k << ' ' << v;
  cmd << " -var dt " << kDt << " -var n " << kSteps << " -var contact " << m.contact_file << " -var out " << dump;
  INFO(cmd.str());
  REQUIRE_MESSAGE(std::system(cmd.str().c_str()) == 0, "lmp failed (is Debian's lammps installed?)");
  std::ifstream in(dump);
  std::map<long, State> states;
  std::string line;
  long step = -1;
  while (std::getline(in, line)) {
    if (line == "ITEM: TIMESTEP") {
      std::getline(in, line);
      step = std::stol(line);
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      State st = s;
      for (int r = 0; r < 2; ++r) {
        std::getline(in, line);
        std::istringstream f(line);
        int id;
        f >> id;
        Grain& g = st[static_cast<std::size_t>(id - 1)];
        f >> g.x[0] >> g.x[1] >> g.x[2] >> g.v[0] >> g.v[1] >> g.v[2] >> g.w[0] >> g.w[1] >> g.w[2];
      }
      states[step] = st;
    }
  }
  REQUIRE(states.count(kSteps) == 1);
  return states;
}

// The tangential velocity of the contact point of 0 relative to 1 (after the contact: as if in
// contact along the line of centres).
std::array<double, 3> contact_slip(const State& s) {
  std::array<double, 3> d, n, out;
  double r = 0;
  for (int k = 0; k < 3; ++k) d[k] = s[0].x[k] - s[1].x[k], r += d[k] * d[k];
  r = std::sqrt(r);
  for (int k = 0; k < 3; ++k) n[k] = d[k] / r;
  std::array<double, 3> W, dv;
  for (int k = 0; k < 3; ++k) W[k] = s[0].R * s[0].w[k] + s[1].R * s[1].w[k], dv[k] = s[0].v[k] - s[1].v[k];
  const std::array<double, 3> nxW = {n[1] * W[2] - n[2] * W[1], n[2] * W[0] - n[0] * W[2], n[0] * W[1] - n[1] * W[0]};
  const double vn = dv[0] * n[0] + dv[1] * n[1] + dv[2] * n[2];
  for (int k = 0; k < 3; ++k) out[k] = dv[k] - vn * n[k] + nxW[k];
  return out;
}
double norm(const std::array<double, 3>& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

void compare(const Model& m) {
  const auto lammps = run_lammps(m);
  for (long step : kCompare) {
    const State a = run_modmd(m, step), &b = lammps.at(step);
    CAPTURE(m.plugin);
    CAPTURE(step);
    double worst = 0;
    for (std::size_t i = 0; i < 2; ++i)
      for (int k = 0; k < 3; ++k) {
        worst = std::max(worst, std::abs(a[i].x[k] - b[i].x[k]) / 10.0);  // the box
        worst = std::max(worst, std::abs(a[i].v[k] - b[i].v[k]) / 1.0);   // the impact speed
        worst = std::max(worst, std::abs(a[i].w[k] - b[i].w[k]) / 3.0);   // the largest spin
      }
    CAPTURE(worst);
    CHECK(worst < 1e-9);
    if (step == kSteps) {  // the tangential restitution of the contact point
      const double before = norm(contact_slip(initial()));
      const double et_modmd = norm(contact_slip(a)) / before, et_lammps = norm(contact_slip(b)) / before;
      CAPTURE(et_modmd);
      CAPTURE(et_lammps);
      CHECK(std::abs(et_modmd - et_lammps) < 1e-9);
      // the contact changed the spins: the comparison covers friction
      CHECK(std::abs(a[0].w[2] - initial()[0].w[2]) > 0.1);
    }
  }
}
}  // namespace

TEST_CASE("hertz-mindlin: oblique impact of spinning grains as LAMMPS pair granular hertz/material tsuji mindlin") {
  compare(hertz_mindlin());
}

TEST_CASE("linear-spring-dashpot: oblique impact of spinning grains as LAMMPS gran/hooke/history") {
  compare(linear_spring_dashpot());
}
