// Test of the morse evaluator through the SDK's host API, as `modmd run` loads it (from
// MODMD_PLUGIN_PATH, set by ctest; MODMD_SIMD selects the instruction-set build). References:
// an all-pairs sum in long double with the exact minimum image, computed here from the formula;
// and -dU/dx by a central difference of the total energy.
#include <cmath>
#include <cstdio>
#include <modmd/scene.hpp>
#include <modmd/simulation.hpp>
#include <string>
#include <vector>

namespace {
int failures = 0;
void check(bool ok, const std::string& what) {
  std::printf("%s: %s\n", ok ? "ok  " : "FAIL", what.c_str());
  if (!ok) ++failures;
}

std::string sci(long double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1e", static_cast<double>(v));
  return b;
}

constexpr long double d0 = 0.8L, alpha = 1.7L, r0 = 1.1L, rc = 2.6L;

// A fcc melt: 200 steps from a lattice at T = 2, so that distances are those of a liquid.
std::string scene(int dim, const char* finder, int threads) {
  const std::string cells = dim == 3 ? "[5, 5, 5]" : "[12, 12]";
  return "[system]\ndimension = " + std::to_string(dim) + "\nseed = 3\n" +
         "[[init]]\nplugin = \"lattice\"\nlattice = \"" + (dim == 3 ? "fcc" : "hexagonal") + "\"\ncells = " + cells +
         "\ndensity = " + (dim == 3 ? "0.7" : "0.6") + "\n" +
         "[[init]]\nplugin = \"maxwell-boltzmann\"\ntemperature = 2.0\n" +
         "[neighbours]\nplugin = \"" + finder + "\"\n" +
         "[[force]]\nplugin = \"morse\"\nd0 = 0.8\nalpha = 1.7\nr0 = 1.1\ncutoff = 2.6\n" +
         "[integrator]\nplugin = \"velocity-verlet\"\ndt = 0.002\n" +
         "[output]\nfile = \"\"\n[run]\nsteps = 200\nthreads = " + std::to_string(threads) + "\n";
}

template <int D>
struct Reference {
  std::vector<std::array<long double, D>> f;
  long double energy = 0, virial = 0;
};
template <int D>
Reference<D> all_pairs(const modmd::Particles<D>& P, const modmd::Box<D>& box) {
  Reference<D> ref;
  ref.f.assign(P.size(), {});
  for (std::size_t i = 0; i < P.size(); ++i)
    for (std::size_t j = i + 1; j < P.size(); ++j) {
      const modmd::Vec<D> d = box.displacement_exact(P.x[i], P.x[j]);
      long double r2 = 0;
      for (int a = 0; a < D; ++a) r2 += static_cast<long double>(d[a]) * d[a];
      const long double r = std::sqrt(r2);
      if (r >= rc) continue;
      const long double e = std::exp(-alpha * (r - r0));
      const long double F = 2 * alpha * d0 * e * (e - 1);  // -dU/dr
      ref.energy += d0 * e * (e - 2);
      ref.virial += F * r;
      for (int a = 0; a < D; ++a) {
        ref.f[i][a] += F * d[a] / r;
        ref.f[j][a] -= F * d[a] / r;
      }
    }
  return ref;
}

template <int D>
void test(const char* finder, int threads) {
  using namespace modmd;
  const std::string what = std::to_string(D) + "D, " + finder + ", " + std::to_string(threads) + " thread(s): ";
  const Scene sc = load_scene_text(scene(D, finder, threads), "<test scene>", {}, "");
  Simulation<D> sim(sc);
  sim.initialize();
  sim.run();
  auto& P = sim.particles();
  const ForceResult r = sim.evaluate(true, true);
  const Reference<D> ref = all_pairs<D>(P, sim.box());
  long double fmax = 0, err = 0;
  for (std::size_t i = 0; i < P.size(); ++i)
    for (int a = 0; a < D; ++a) {
      fmax = std::max(fmax, std::fabs(ref.f[i][a]));
      err = std::max(err, std::fabs(ref.f[i][a] - P.f[i][a]));
    }
  check(fmax > 0.1 && err / fmax < 1e-12, what + "forces equal the all-pairs sum (relative " + sci(err / fmax) + ")");
  check(std::fabs(r.energy - ref.energy) < 1e-12 * std::fabs(ref.energy), what + "energy equals the all-pairs sum");
  check(std::fabs(r.virial - ref.virial) < 1e-11 * std::fabs(ref.virial), what + "virial equals the all-pairs sum");
  check(sim.evaluate(false, false).energy == 0.0, what + "no energy unless asked for");
  // F = -dU/dx, central difference (error O(h^2) ~ 1e-9 of the force scale)
  const double h = 1e-5;
  double fd_err = 0;
  for (std::size_t i : {std::size_t{0}, P.size() / 2})
    for (int a = 0; a < D; ++a) {
      const double x = P.x[i][a];
      P.x[i][a] = x + h;
      const double up = sim.evaluate(true, false).energy;
      P.x[i][a] = x - h;
      const double down = sim.evaluate(true, false).energy;
      P.x[i][a] = x;
      sim.evaluate(false, false);
      fd_err = std::max(fd_err, std::fabs(-(up - down) / (2 * h) - P.f[i][a]) / static_cast<double>(fmax));
    }
  check(fd_err < 1e-6, what + "F = -dU/dx by a central difference (relative " + sci(fd_err) + ")");
}
}  // namespace

int main() {
  try {
    for (int threads : {1, 2}) {
      test<3>("cell-list", threads);
      test<2>("cell-list", threads);
    }
    test<3>("brute-force", 1);
    test<2>("brute-force", 1);
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  std::printf("%s\n", failures ? "FAILED" : "all passed");
  return failures ? 1 : 0;
}
