// A grain on an incline (analytic): a sphere (3D) or a disc (2D) on a plane wall under gravity
// tilted by theta. Rolling without slipping (tan theta < (7/2) mu in 3D, 3 mu in 2D) it
// accelerates at a = g sin(theta) / (1 + I / (m R^2)): (5/7) g sin(theta) for the sphere,
// (2/3) g sin(theta) for the disc; above that it slides at a = g (sin(theta) - mu cos(theta)).
// The wall is the plane z = 0 (y = 0 in 2D) and gravity is tilted instead of the plane. The
// acceleration is measured from the velocity along the slope at two times after the normal
// bounce of the drop has died out; checked within 1 %, with the slip velocity at the contact.
#include <doctest/doctest.h>
#include <fmt/format.h>

#include <cmath>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {
constexpr double kG = 9.81, kPi = 3.14159265358979323846;

struct Motion {
  double v = 0, slip = 0;  // velocity along the slope, slip velocity of the contact point
};

template <int D>
Motion roll(double theta, double mu, long steps) {
  const double s = std::sin(theta), c = std::cos(theta);
  const std::string pos = D == 3 ? "[10.0, 10.0, 1.0]" : "[10.0, 1.0]";
  const std::string g = D == 3 ? fmt::format("[{}, 0.0, {}]", kG * s, -kG * c) : fmt::format("[{}, {}]", kG * s, -kG * c);
  const std::string at = D == 3 ? "[0.0, 0.0, 0.0]" : "[0.0, 0.0]", up = D == 3 ? "[0.0, 0.0, 1.0]" : "[0.0, 1.0]";
  const std::string box = D == 3 ? "[100.0, 20.0, 20.0]" : "[100.0, 20.0]";
  const std::string toml = fmt::format(R"(
[system]
dimension = {D}
[box]
lengths = {box}
periodic = false
[[init]]
plugin = "particles"
positions = {pos}
radii = [1.0]
masses = [1.0]
[[force]]
plugin = "gravity"
g = {g}
[[force]]
plugin = "wall"
point = {at}
normal = {up}
youngs_modulus = 1.0e6
poisson_ratio = 0.3
restitution = 0.3
friction = {mu}
[integrator]
plugin = "velocity-verlet"
dt = 1.0e-4
[run]
steps = {steps}
)",
                                       fmt::arg("D", D), fmt::arg("box", box), fmt::arg("pos", pos), fmt::arg("g", g),
                                       fmt::arg("at", at), fmt::arg("up", up), fmt::arg("mu", mu),
                                       fmt::arg("steps", steps));
  Simulation<D> sim(test::scene_from(toml));
  sim.initialize();
  sim.run();
  const auto& P = sim.particles();
  const auto& w = P.field(fields::angular_velocity);
  // the contact point at -R n: its velocity along x is v_x - R w_y (3D), v_x + R w_z (2D)
  const double spin = D == 3 ? -w[1] : w[0];
  return {P.v[0][0], P.v[0][0] + spin};
}

// The acceleration between t = 0.2 and t = 1.0, and the slip at t = 1.0 relative to the speed.
template <int D>
std::pair<double, double> acceleration(double theta, double mu) {
  const Motion a = roll<D>(theta, mu, 2000), b = roll<D>(theta, mu, 10000);
  return {(b.v - a.v) / 0.8, b.slip / b.v};
}

template <int D>
void check_incline(double theta, double mu) {
  const double s = std::sin(theta), c = std::cos(theta);
  const double shape = D == 3 ? 0.4 : 0.5;            // I / (m R^2)
  const double limit = (1.0 + 1.0 / shape) * mu;     // tan theta below it: rolling (7/2 mu, 3 mu)
  const bool rolls = std::tan(theta) < limit;
  const double expected = rolls ? kG * s / (1.0 + shape) : kG * (s - mu * c);
  const auto [a, slip] = acceleration<D>(theta, mu);
  CAPTURE(D);
  CAPTURE(theta);
  CAPTURE(mu);
  CAPTURE(a);
  CAPTURE(expected);
  CAPTURE(slip);
  CHECK(std::abs(a / expected - 1.0) < 0.01);
  if (rolls) CHECK(std::abs(slip) < 0.01);
  else CHECK(slip > 0.1);
}
}  // namespace

TEST_CASE("incline: a sphere rolls at (5/7) g sin(theta) below tan(theta) = (7/2) mu, slides above") {
  check_incline<3>(kPi / 6, 0.5);   // tan = 0.58 < 1.75: rolls
  check_incline<3>(kPi / 6, 0.1);   // tan = 0.58 > 0.35: slides
  check_incline<3>(kPi / 12, 0.1);  // tan = 0.27 < 0.35: rolls, near the limit
}

TEST_CASE("incline: a disc rolls at (2/3) g sin(theta) below tan(theta) = 3 mu, slides above") {
  check_incline<2>(kPi / 6, 0.5);   // tan = 0.58 < 1.5: rolls
  check_incline<2>(kPi / 6, 0.1);   // tan = 0.58 > 0.3: slides
  check_incline<2>(kPi / 4, 0.3);   // tan = 1 > 0.9: slides
}
