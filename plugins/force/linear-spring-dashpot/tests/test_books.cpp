// Dense frictional grains in a periodic box (27 overlapping grains, random velocities and spins,
// sliding and rolling friction, damping), for linear-spring-dashpot and hertz-mindlin:
//  - the energy books: K + K_rot + U (normal elastic and springs' energy) + dissipated stays
//    constant while most of the energy is dissipated; the books close to first order in dt
//    (docs/granular-friction.md): the error is below 6 % of the dissipated energy at dt = 1e-3
//    (about 1/60 of the contact time) and at dt / 2 at most 0.6 of that at dt;
//  - checkpoint-and-continue with tangential and rolling springs alive (stopped at step 700 while
//    grains touch, across list rebuilds and re-sorts) is bit-identical to an uninterrupted run.
#include <doctest/doctest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <map>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
const char* kLinear = R"(plugin = "linear-spring-dashpot"
kn = 2.0e3
kt = 600.0
gamma_n = 5.0
gamma_t = 2.0
friction = 0.4
rolling_friction = 0.05)";
const char* kHertz = R"(plugin = "hertz-mindlin"
youngs_modulus = 2.0e4
poisson_ratio = 0.3
restitution = 0.7
friction = 0.4
rolling_friction = 0.05)";

// 3 x 3 x 3 grains of radii 0.95 ... 1.05 at spacing 2, velocities of size about 1.
std::string grains_scene(const std::string& force, double dt, long steps, const std::string& file = "") {
  std::string pos, vel, rad;
  int n = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c, ++n) {
        const double u = std::sin(1.7 * n + 0.3), v = std::cos(2.3 * n), w = std::sin(0.7 * n * n + 1.1);
        pos += fmt::format("{}{}, {}, {}", n ? ", " : "", 1.0 + 2.0 * a, 1.0 + 2.0 * b, 1.0 + 2.0 * c);
        vel += fmt::format("{}{}, {}, {}", n ? ", " : "", u, v, w);
        rad += fmt::format("{}{}", n ? ", " : "", 1.0 + 0.05 * std::sin(3.1 * n));
      }
  const std::string output =
      file.empty() ? "" : fmt::format("[output]\nfile = \"{}\"\ntrajectory_every = 0\ncheckpoint_every = 250\n", file);
  return fmt::format(R"(
[system]
dimension = 3
seed = 5
[box]
lengths = [6.0, 6.0, 6.0]
periodic = true
[[init]]
plugin = "particles"
positions = [{}]
velocities = [{}]
radii = [{}]
[neighbours]
plugin = "cell-list"
skin = 0.2
sort_every = 3
[[force]]
{}
[integrator]
plugin = "velocity-verlet"
dt = {}
[[analyzer]]
plugin = "thermo"
every = 10
{}
[run]
steps = {}
)",
                     pos, vel, rad, force, dt, output, steps);
}

void spin_up(Particles<3>& P) {
  auto& w = P.field(fields::angular_velocity);
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = 2.0 * std::sin(0.9 * static_cast<double>(i) + 0.2);
}
double total_dissipated(const Particles<3>& P) {
  double s = 0;
  for (double d : P.field("dissipated_energy")) s += d;
  return s;
}

struct Books {
  double start, end, dissipated;  // K + K_rot + U at the start and the end, dissipated in between
};
Books books(const std::string& force, double dt, double duration) {
  Simulation<3> sim(test::scene_from(grains_scene(force, dt, std::lround(duration / dt))));
  sim.initialize();
  spin_up(sim.particles());
  std::map<double, double> total;
  RunOptions o;
  o.on_scalar = [&](const std::string& name, std::uint64_t, double t, double v) {
    if (name == "total_energy") total[t] = v * 27.0;
  };
  sim.run(o);
  return {total.begin()->second, total.rbegin()->second, total_dissipated(sim.particles())};
}

void check_books(const std::string& force) {
  const Books a = books(force, 1e-3, 4.0), b = books(force, 5e-4, 4.0);
  const double err_a = std::abs(a.end + a.dissipated - a.start), err_b = std::abs(b.end + b.dissipated - b.start);
  CAPTURE(a.start);
  CAPTURE(a.end);
  CAPTURE(a.dissipated);
  CAPTURE(err_a);
  CAPTURE(err_b);
  CHECK(a.dissipated > 0.5 * a.start);  // most of the energy went
  CHECK(err_a < 0.06 * a.dissipated);
  CHECK(err_b < 0.6 * err_a);
}
}  // namespace

TEST_CASE("energy books of dense frictional grains: K + K_rot + U + dissipated is conserved") {
  SUBCASE("linear-spring-dashpot") { check_books(kLinear); }
  SUBCASE("hertz-mindlin") { check_books(kHertz); }
}

TEST_CASE("checkpoint-and-continue with tangential and rolling springs alive is bit-identical") {
  for (const char* force : {kLinear, kHertz}) {
    CAPTURE(force);
    const auto dir = std::filesystem::temp_directory_path() / fmt::format("modmd-friction-restart-{}", ::getpid());
    std::filesystem::create_directories(dir);
    const std::string full = (dir / "full.h5").string(), part = (dir / "part.h5").string();
    Particles<3> ref;
    RunSummary sref;
    {
      Simulation<3> sim(test::scene_from(grains_scene(force, 2e-3, 1500, full)));
      sim.initialize();
      spin_up(sim.particles());
      sref = sim.run();
      ref = sim.particles();
    }
    CHECK(sref.neighbour_builds > 5);
    volatile std::sig_atomic_t stop = 0;
    double touching_at_stop = 0;
    {
      Simulation<3> sim(test::scene_from(grains_scene(force, 2e-3, 1500, part)));
      sim.initialize();
      spin_up(sim.particles());
      RunOptions opts;
      opts.stop = &stop;
      opts.on_scalar = [&](const std::string& name, std::uint64_t step, double, double v) {
        if (name == "potential_energy" && step == 700) {
          touching_at_stop = v;
          stop = 1;
        }
      };
      CHECK(sim.run(opts).interrupted);
    }
    CHECK(touching_at_stop > 0);  // contacts (and their springs) alive at the checkpoint
    Simulation<3> sim(test::scene_from(grains_scene(force, 2e-3, 1500, part)));
    sim.restore(checkpoint_name(part));
    const RunSummary scont = sim.run();
    CHECK(scont.first_step == 701);
    const auto& P = sim.particles();
    REQUIRE(P.size() == ref.size());
    std::size_t same = 0;
    for (std::size_t i = 0; i < P.size(); ++i) {
      bool eq = P.id[i] == ref.id[i];
      for (int k = 0; k < 3; ++k) eq = eq && P.x[i][k] == ref.x[i][k] && P.v[i][k] == ref.v[i][k];
      for (int k = 0; k < 3; ++k)
        eq = eq && P.field(fields::angular_velocity)[3 * i + k] == ref.field(fields::angular_velocity)[3 * i + k] &&
             P.field(fields::torque)[3 * i + k] == ref.field(fields::torque)[3 * i + k];
      eq = eq && P.field("dissipated_energy")[i] == ref.field("dissipated_energy")[i];
      same += eq;
    }
    CHECK(same == P.size());
    for (const auto& [name, v] : sref.last) {
      CAPTURE(name);
      CHECK(scont.last.at(name) == v);
    }
    std::filesystem::remove_all(dir);
  }
}
