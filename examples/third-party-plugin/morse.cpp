// morse: a pair force written as an evaluator of modmd's pair layer (docs/writing-plugins.md).
//   U(r) = D0 [exp(-2 a (r - r0)) - 2 exp(-a (r - r0))],  r < r_c   (minimum -D0 at r0)
// The layer does the rest: neighbour list, threads, SIMD, energy only when asked for.
#include <modmd/pair.hpp>

struct Morse {
  double d0, alpha, r0, rc;
  explicit Morse(const modmd::Params& p)
      : d0(p.number("d0")), alpha(p.number("alpha")), r0(p.number("r0")), rc(p.number("cutoff")) {}
  double cutoff() const { return rc; }
  // p.number is double or a SIMD vector of pairs: one body for both.
  template <class P>
  void operator()(P& p) const {
    const auto r = modmd::pair::sqrt(p.r2), inv_r = 1.0 / r;  // (1/r early: off the path through exp)
    const auto e = modmd::pair::exp(-alpha * (r - r0));
    p.force = 2.0 * alpha * d0 * e * (e - 1.0) * inv_r;  // |F| / r, positive = repulsive
    p.energy = d0 * e * (e - 2.0);
  }
};

MODMD_PAIR_PLUGIN(Morse, "morse", "1.0", "Morse pair potential D0 [exp(-2a(r-r0)) - 2 exp(-a(r-r0))]",
                  {modmd::positive(modmd::param_float("d0", 1.0, "energy", "well depth D0")),
                   modmd::positive(modmd::param_float("alpha", 2.0, "1/length", "inverse width a")),
                   modmd::positive(modmd::param_float("r0", 1.0, "length", "distance of the minimum")),
                   modmd::positive(modmd::param_float("cutoff", 2.5, "length", "interaction cutoff r_c"))})
