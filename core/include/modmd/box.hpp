#pragma once
#include <array>
#include <cmath>

#include "modmd/vec.hpp"

namespace modmd {

// Orthorhombic box [0, L_0) x ... x [0, L_{D-1}), periodic per axis or not.
template <int D>
class Box {
 public:
  Box() { set({}, {}); }
  Box(const Vec<D>& lengths, const std::array<bool, D>& periodic) { set(lengths, periodic); }

  void set(const Vec<D>& lengths, const std::array<bool, D>& periodic) {
    L_ = lengths;
    periodic_ = periodic;
    for (int k = 0; k < D; ++k) {
      Lp_[k] = periodic_[k] ? L_[k] : 0.0;
      inv_L_[k] = (periodic_[k] && L_[k] > 0) ? 1.0 / L_[k] : 0.0;
    }
  }
  const Vec<D>& lengths() const { return L_; }
  double length(int k) const { return L_[k]; }
  bool periodic(int k) const { return periodic_[k]; }
  const std::array<bool, D>& periodic() const { return periodic_; }
  double volume() const {
    double v = 1;
    for (int k = 0; k < D; ++k) v *= L_[k];
    return v;
  }
  bool valid() const {
    for (int k = 0; k < D; ++k)
      if (!(L_[k] > 0) || !std::isfinite(L_[k])) return false;
    return true;
  }

  // Minimum image of a displacement with |d| < 8 L (positions are wrapped at every neighbour
  // list rebuild and move less than the skin in between). round(d/L) = trunc(d/L + 8.5) - 8 there:
  // a truncating conversion, branch-free and available without SSE4.1 (std::nearbyint would be
  // a library call in a portable build). Non-periodic axes have Lp = 0.
  void minimum_image(Vec<D>& d) const {
    for (int k = 0; k < D; ++k)
      d[k] -= Lp_[k] * (static_cast<double>(static_cast<int>(d[k] * inv_L_[k] + 8.5)) - 8.0);
  }
  Vec<D> displacement(const Vec<D>& a, const Vec<D>& b) const {  // a - b, minimum image
    Vec<D> d;
    for (int k = 0; k < D; ++k) d[k] = a[k] - b[k];
    minimum_image(d);
    return d;
  }
  // Exact minimum image for arbitrary displacements (slow path, for tests and initializers).
  Vec<D> displacement_exact(const Vec<D>& a, const Vec<D>& b) const {
    Vec<D> d;
    for (int k = 0; k < D; ++k) {
      d[k] = a[k] - b[k];
      if (periodic_[k]) d[k] -= L_[k] * std::round(d[k] / L_[k]);
    }
    return d;
  }
  // Brings x into [0, L) on periodic axes and counts the box crossings in image.
  void wrap(Vec<D>& x, IVec<D>& image) const {
    for (int k = 0; k < D; ++k) {
      if (!periodic_[k]) continue;
      const double n = std::floor(x[k] / L_[k]);
      if (n != 0.0) {
        x[k] -= n * L_[k];
        if (x[k] >= L_[k]) x[k] -= L_[k];  // rounding at the upper face
        if (x[k] < 0) x[k] = 0;
        image[k] += static_cast<std::int32_t>(n);
      }
    }
  }

 private:
  Vec<D> L_{}, Lp_{}, inv_L_{};
  std::array<bool, D> periodic_{};
};

}  // namespace modmd
