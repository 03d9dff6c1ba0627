// Timing of the exact union-of-balls functionals (plugins/analyzer/minkowski/union_geometry.*):
// Poisson points in a periodic cube at density rho, `radii` radii from 0 to the radius where
// the volume fraction passes 0.999. Prints N, the time (best of `repeat`) and time / (N log N).
// usage: bench_minkowski [D=3] [N...]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <vector>

#include "union_geometry.hpp"

int main(int argc, char** argv) {
  const int D = argc > 1 ? std::atoi(argv[1]) : 3;
  std::vector<int> ns;
  for (int i = 2; i < argc; ++i) ns.push_back(std::atoi(argv[i]));
  if (ns.empty()) ns = {1000, 4000};
  const double rho = 1.0;
  const int nr = 100;
  // Boolean model: 1 - exp(-rho V_ball(R)) = 0.999
  const double eta = -std::log(1e-3);
  const double rmax = D == 3 ? std::cbrt(3 * eta / (4 * M_PI * rho)) : std::sqrt(eta / (M_PI * rho));
  std::vector<double> radii;
  for (int i = 0; i < nr; ++i) radii.push_back(rmax * (i + 1) / nr);
  std::printf("# D=%d rho=%g radii=%d (%.4g .. %.4g), periodic cube, one thread\n", D, rho, nr, radii[0], rmax);
  std::printf("%8s %12s %12s %16s %10s\n", "N", "wall_s", "cpu_s", "cpu_us/(Nlog2N)", "phi0(Rmax)");
  for (int n : ns) {
    std::mt19937_64 gen(12345 + n);
    const double L = std::pow(n / rho, 1.0 / D);
    std::uniform_real_distribution<double> u(0, L);
    double best = 1e300, best_cpu = 1e300, last = 0;
    const int repeat = n <= 20000 ? 3 : 1;
    for (int r = 0; r < repeat; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      if (D == 3) {
        std::vector<std::array<double, 3>> x(n);
        for (auto& p : x) p = {u(gen), u(gen), u(gen)};
        const auto f = modmd::minkowski::union_of_balls(x, {L, L, L}, {true, true, true}, radii);
        last = f.back().volume / (n * modmd::minkowski::mnu_ball(0, rmax));
      } else {
        std::vector<std::array<double, 2>> x(n);
        for (auto& p : x) p = {u(gen), u(gen)};
        const auto f = modmd::minkowski::union_of_discs(x, {L, L}, {true, true}, radii);
        last = f.back().area / (n * modmd::minkowski::mnu_disc(0, rmax));
      }
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double c = double(std::clock() - c0) / CLOCKS_PER_SEC;
      best = std::min(best, t);
      best_cpu = std::min(best_cpu, c);
    }
    std::printf("%8d %12.4f %12.4f %16.4f %10.5f\n", n, best, best_cpu, 1e6 * best_cpu / (n * std::log2(double(n))), last);
  }
}
