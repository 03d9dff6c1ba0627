// The voxel reference (reference.hpp: counting grid points inside the union, what the thesis'
// program did) against the exact volume: its error falls with the grid spacing h, and the
// exact value is what it converges to. Prints the table used in docs/minkowski.md.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "reference.hpp"
#include "union_geometry.hpp"

TEST_CASE("voxel volume converges to the exact volume") {
  std::mt19937_64 gen(11);
  const double L = 4.0;
  std::uniform_real_distribution<double> u(0, L);
  std::vector<std::array<double, 3>> c(60);
  for (auto& p : c) p = {u(gen), u(gen), u(gen)};
  for (double R : {0.4, 0.8}) {
    const double exact = modmd::minkowski::union_of_balls(c, {L, L, L}, {true, true, true}, {R})[0].volume;
    double first = 0, last = 0;
    std::printf("# R = %.2f exact V = %.12f\n#   n        h       V_voxel      rel_error\n", R, exact);
    for (int n : {8, 16, 32, 64, 128, 256}) {
      const double v = mref::voxel_volume(c, {L, L, L}, R, n);
      const double err = std::fabs(v - exact) / exact;
      std::printf("%5d %8.5f %14.8f %12.3e\n", n, L / n, v, err);
      if (n == 16) first = err;
      last = err;
    }
    CHECK(last < first / 10);  // h 16x smaller: error at least 10x smaller
    CHECK(last < 1e-3);
  }
}
