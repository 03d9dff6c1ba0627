#pragma once
#include <array>
#include <cstdint>

namespace modmd {

// A point or displacement in D dimensions. Plain array: particles are stored as arrays of these
// (x0 y0 z0 x1 y1 z1 ...), the layout the pair loops stream through.
template <int D>
using Vec = std::array<double, D>;
template <int D>
using IVec = std::array<std::int32_t, D>;

template <int D>
inline double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0;
  for (int k = 0; k < D; ++k) s += a[k] * b[k];
  return s;
}

}  // namespace modmd
