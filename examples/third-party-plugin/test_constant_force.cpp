// Unit test of the constant-force plugin through the SDK's host API (scene.hpp, simulation.hpp):
// the plugin is loaded exactly as `modmd run` loads it, from MODMD_PLUGIN_PATH (set by ctest).
// No test framework, to keep the example's dependencies to modmd itself.
#include <cmath>
#include <cstdio>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <string>

namespace {
int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}
bool close(double a, double b, double tol = 1e-12) { return std::abs(a - b) <= tol * (1.0 + std::abs(b)); }

std::string scene(int dim, const std::string& field) {
  return "[system]\ndimension = " + std::to_string(dim) + "\nseed = 7\n" +
         "[box]\nlengths = " + (dim == 3 ? "[4.0, 5.0, 6.0]" : "[4.0, 5.0]") + "\n" +
         "[[init]]\nplugin = \"random\"\ncount = 5\n" +
         "[[force]]\nplugin = \"constant-force\"\nfield = " + field + "\n" +
         "[output]\nfile = \"\"\n[run]\nsteps = 0\n";
}

template <int D>
void test_dimension(const std::string& field, const modmd::Vec<D>& F) {
  using namespace modmd;
  const Scene sc = load_scene_text(scene(D, field), "<test scene>", {}, "");
  Simulation<D> sim(sc);
  sim.initialize();
  auto& P = sim.particles();
  const std::string dim = std::to_string(D) + "D: ";
  check(P.has_image(), dim + "the plugin's requirements() enabled image counters");

  auto energy = [&] { return sim.evaluate(true, false).energy; };
  auto expected_energy = [&] {
    double u = 0;
    for (std::size_t i = 0; i < P.size(); ++i)
      for (int a = 0; a < D; ++a) u -= F[a] * (P.x[i][a] + P.image[i][a] * sim.box().length(a));
    return u;
  };

  const ForceResult r = sim.evaluate(true, true);
  bool forces_ok = true;
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int a = 0; a < D; ++a) forces_ok &= P.f[i][a] == F[a];
  check(forces_ok, dim + "every particle feels exactly F");
  check(close(r.energy, expected_energy()), dim + "U = -sum F . x");
  check(r.virial == 0.0, dim + "no virial contribution");

  // F = -dU/dx: U is linear, so a finite difference is exact up to rounding.
  const double h = 1e-3, u0 = energy();
  for (int a = 0; a < D; ++a) {
    P.x[2][a] += h;
    const double du = energy() - u0;
    P.x[2][a] -= h;
    check(close(-du / h, F[a], 1e-9), dim + "F = -dU/dx along axis " + std::to_string(a));
  }

  // Moving a particle by one box length while counting the crossing leaves U unchanged.
  P.x[1][0] += sim.box().length(0);
  P.image[1][0] -= 1;
  check(close(energy(), u0), dim + "U uses unwrapped positions (x + image L)");

  // Energy is not touched when nobody asked for it.
  check(sim.evaluate(false, false).energy == 0.0, dim + "no energy unless requested");
}

void test_rejects_infinite_field() {
  using namespace modmd;
  try {
    const Scene sc = load_scene_text(scene(3, "[inf, 0.0, 0.0]"), "<test scene>", {}, "");
    check(false, "a non-finite field is rejected");
  } catch (const SceneError& e) {
    const std::string msg = e.diagnostics.empty() ? "" : e.diagnostics.front().message;
    check(msg.find("'field' entries must be finite, got inf") != std::string::npos,
          "a non-finite field is rejected by the schema check at 'field': " + msg);
  }
}
}  // namespace

int main() {
  try {
    test_dimension<3>("[0.3, -0.2, 0.7]", {0.3, -0.2, 0.7});
    test_dimension<2>("[-1.5, 0.25]", {-1.5, 0.25});
    test_rejects_infinite_field();
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", failures ? "FAILED" : "all passed");
  return failures ? 1 : 0;
}
