#pragma once
// Independent Lennard-Jones reference for the force tests: an O(N^2) pair sum in long double
// with the exact minimum image, written from the textbook formulas (sigma = epsilon = 1).
#include <array>
#include <cmath>
#include <vector>

#include <modmd/box.hpp>
#include <modmd/particles.hpp>

namespace modmd::test {
template <int D>
struct LjReference {
  long double energy = 0, virial = 0;
  std::vector<std::array<long double, D>> f;
};

template <int D>
LjReference<D> lj_reference(const Particles<D>& p, const Box<D>& box, double rc, bool shift) {
  LjReference<D> r;
  r.f.assign(p.size(), {});
  const long double rc2 = (long double)rc * rc;
  const long double src6 = 1.0L / (rc2 * rc2 * rc2);
  const long double ushift = shift ? 4.0L * (src6 * src6 - src6) : 0.0L;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      std::array<long double, D> d;
      long double r2 = 0;
      for (int k = 0; k < D; ++k) {
        long double dk = (long double)p.x[i][k] - p.x[j][k];
        if (box.periodic(k)) dk -= box.length(k) * std::round(dk / box.length(k));
        d[k] = dk;
        r2 += dk * dk;
      }
      if (r2 >= rc2) continue;
      const long double rr = std::sqrt(r2);
      const long double s6 = 1.0L / (r2 * r2 * r2);
      r.energy += 4.0L * (s6 * s6 - s6) - ushift;
      const long double F = 24.0L * (2.0L * s6 * s6 - s6) / rr;  // -dU/dr
      r.virial += F * rr;
      for (int k = 0; k < D; ++k) {
        r.f[i][k] += F * d[k] / rr;
        r.f[j][k] -= F * d[k] / rr;
      }
    }
  return r;
}
}  // namespace modmd::test
