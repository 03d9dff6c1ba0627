#pragma once
// The `center` parameter of the external central forces (harmonic-trap, kepler): the point
// given in the scene, or the centre of the box once it is known (setup).
#include <modmd/component.hpp>
#include <modmd/params.hpp>

namespace modmd::forces {

template <int D>
class Center {
 public:
  explicit Center(const Params& p) {
    if (!p.has("center")) return;
    const auto c = p.numbers("center");
    for (int a = 0; a < D; ++a) c_[a] = c[a];
    given_ = true;
  }
  void setup(const Box<D>& box) {
    if (!given_)
      for (int a = 0; a < D; ++a) c_[a] = 0.5 * box.length(a);
  }
  const Vec<D>& point() const { return c_; }

 private:
  Vec<D> c_{};
  bool given_ = false;
};

}  // namespace modmd::forces
