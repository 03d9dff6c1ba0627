// Structure of sphere (disc) packings: packing fraction, contacts, neighbour count within r,
// minimum gap and Steinhardt bond order (Q6 in 3D; psi6 in 2D). Reads the radius field.
//
//   packing_fraction     sum_i V(R_i) / V_box  (overlaps are not subtracted)
//   contact_number       2 * #contacts / N, contact: r_ij <= (R_i + R_j)(1 + contact_tolerance)
//   contact_number_nr    the same without rattlers (particles with fewer than D + 1 contacts,
//                        removed iteratively), and rattler_fraction
//   min_gap              min over pairs of (r_ij - R_i - R_j) / mean radius (< 0: overlap)
//   neighbour_count      vector: mean number of centres within r_k of a centre,
//                        r_k = (k + 1) * r_max / bins in units of the mean diameter
//                        (the thesis' Fig. 3.13; Mason 1968); neighbour_count_r holds r_k
//   q6_global            Q6 = sqrt(4 pi / 13 sum_m |<Y_6m>_bonds|^2) (3D), |<exp(6 i theta)>| (2D)
//   q6_local             mean over particles of q6(i) (the same over the bonds of i)
//   crystalline_fraction particles with >= crystal_bonds neighbours j whose normalised q6(i).q6(j)*
//                        exceeds crystal_threshold (ten Wolde, Ruiz-Montero, Frenkel 1996)
// Bonds for the order parameters: r_ij < bond_cutoff * (R_i + R_j).
#include <algorithm>
#include <cmath>
#include <complex>
#include <modmd/plugin.hpp>
#include <vector>

namespace {
using namespace modmd;
constexpr double kPi = 3.14159265358979323846;

// All pairs closer than rc (minimum image) via a cell grid; brute force for small boxes.
template <int D, class F>
void for_pairs(const Particles<D>& P, const Box<D>& box, double rc, F&& f) {
  const std::size_t n = P.size();
  std::array<int, D> nc;
  bool cells = true;
  std::size_t ncell = 1;
  for (int k = 0; k < D; ++k) {
    nc[k] = static_cast<int>(std::floor(box.length(k) / rc));
    if (nc[k] < 3 || !box.periodic(k)) cells = false;
    ncell *= static_cast<std::size_t>(std::max(nc[k], 1));
  }
  const double rc2 = rc * rc;
  auto pair = [&](std::size_t i, std::size_t j) {
    const Vec<D> d = box.displacement_exact(P.x[j], P.x[i]);
    const double r2 = dot<D>(d, d);
    if (r2 < rc2) f(i, j, d, std::sqrt(r2));
  };
  if (!cells || ncell > 8 * n + 64) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) pair(i, j);
    return;
  }
  std::vector<std::vector<std::uint32_t>> bin(ncell);
  std::vector<std::array<int, D>> cof(n);
  auto flat = [&](const std::array<int, D>& c) {
    std::size_t x = 0;
    for (int k = D - 1; k >= 0; --k) x = x * static_cast<std::size_t>(nc[k]) + static_cast<std::size_t>(c[k]);
    return x;
  };
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < D; ++k) {
      const double L = box.length(k);
      double u = P.x[i][k] - L * std::floor(P.x[i][k] / L);
      cof[i][k] = std::clamp(static_cast<int>(u / L * nc[k]), 0, nc[k] - 1);
    }
    bin[flat(cof[i])].push_back(static_cast<std::uint32_t>(i));
  }
  const int nstencil = D == 3 ? 27 : 9;
  for (std::size_t i = 0; i < n; ++i)
    for (int s = 0; s < nstencil; ++s) {
      std::array<int, D> c;
      int t = s;
      for (int k = 0; k < D; ++k) {
        c[k] = (cof[i][k] + (t % 3) - 1 + nc[k]) % nc[k];
        t /= 3;
      }
      for (std::uint32_t j : bin[flat(c)])
        if (j > i) pair(i, j);
    }
}

template <int D>
class Packing final : public Analyzer<D> {
 public:
  explicit Packing(const Params& p)
      : tol_(p.number("contact_tolerance")),
        rmax_(p.number("neighbour_r_max")),
        bins_(static_cast<int>(p.integer("neighbour_bins"))),
        bond_(p.number("bond_cutoff")),
        thr_(p.number("crystal_threshold")),
        nbonds_(p.has("crystal_bonds") ? static_cast<int>(p.integer("crystal_bonds")) : (D == 3 ? 7 : 4)) {}
  Requirements requirements() const override {
    Requirements r;
    r.fields = {fields::radius};
    return r;
  }
  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    const auto& P = ctx.particles;
    const auto& R = P.field(fields::radius);
    const std::size_t n = P.size();
    double vol = 0, mean = 0, rmaxp = 0;
    for (std::size_t i = 0; i < n; ++i) {
      vol += D == 3 ? 4.0 / 3.0 * kPi * R[i] * R[i] * R[i] : kPi * R[i] * R[i];
      mean += R[i];
      rmaxp = std::max(rmaxp, R[i]);
    }
    mean /= static_cast<double>(n);
    out.scalar("packing_fraction", vol / ctx.box.volume());

    const double dmean = 2 * mean;
    const double rc = std::max({rmax_ * dmean, 2 * rmaxp * (1 + tol_), 2 * rmaxp * bond_}) * (1 + 1e-12);
    std::vector<std::vector<std::uint32_t>> contacts(n);
    std::vector<double> hist(static_cast<std::size_t>(bins_), 0.0);
    double min_gap = std::numeric_limits<double>::infinity();
    // bond order accumulators
    constexpr int M = D == 3 ? 7 : 1;  // m = 0..6 (3D); one complex psi6 (2D)
    std::vector<std::array<std::complex<double>, M>> qlm(n);
    std::vector<int> nb(n, 0);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> bonds;
    for_pairs<D>(P, ctx.box, rc, [&](std::size_t i, std::size_t j, const Vec<D>& d, double r) {
      const double sum = R[i] + R[j];
      min_gap = std::min(min_gap, (r - sum) / mean);
      if (r <= sum * (1 + tol_)) {
        contacts[i].push_back(static_cast<std::uint32_t>(j));
        contacts[j].push_back(static_cast<std::uint32_t>(i));
      }
      const double rd = r / dmean;
      if (rd < rmax_) {
        const auto k0 = static_cast<std::size_t>(std::max(0.0, std::ceil(rd / rmax_ * bins_ - 1)));
        if (k0 < hist.size()) hist[k0] += 2;  // counted for i and for j; cumulated below
      }
      if (r < bond_ * sum) {
        bonds.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
        ++nb[i];
        ++nb[j];
        if constexpr (D == 3) {
          const double ct = std::clamp(d[2] / r, -1.0, 1.0);
          const double theta = std::acos(ct), phi = std::atan2(d[1], d[0]);
          for (int m = 0; m < M; ++m) {
            const double y = std::sph_legendre(6, static_cast<unsigned>(m), theta);
            const std::complex<double> e = std::polar(1.0, m * phi);
            // the bond seen from j is -d: Y_6m(-d) = (-1)^6 Y_6m(d)
            qlm[i][static_cast<std::size_t>(m)] += y * e;
            qlm[j][static_cast<std::size_t>(m)] += y * e;
          }
        } else {
          const std::complex<double> e = std::polar(1.0, 6 * std::atan2(d[1], d[0]));
          qlm[i][0] += e;
          qlm[j][0] += e;  // exp(6 i (theta + pi)) = exp(6 i theta)
        }
      }
    });
    // contacts and rattlers
    std::size_t nc2 = 0;
    for (auto& c : contacts) nc2 += c.size();
    out.scalar("contact_number", static_cast<double>(nc2) / static_cast<double>(n));
    std::vector<int> z(n);
    std::vector<char> rattler(n, 0);
    for (std::size_t i = 0; i < n; ++i) z[i] = static_cast<int>(contacts[i].size());
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t i = 0; i < n; ++i)
        if (!rattler[i] && z[i] < D + 1) {
          rattler[i] = 1;
          changed = true;
          for (auto j : contacts[i])
            if (!rattler[j]) --z[j];
        }
    }
    double zs = 0, nnr = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (!rattler[i]) {
        zs += z[i];
        nnr += 1;
      }
    out.scalar("contact_number_nr", nnr > 0 ? zs / nnr : 0.0);
    out.scalar("rattler_fraction", 1.0 - nnr / static_cast<double>(n));
    out.scalar("min_gap", min_gap, "length");
    for (std::size_t k = 1; k < hist.size(); ++k) hist[k] += hist[k - 1];
    for (auto& h : hist) h /= static_cast<double>(n);
    out.vector("neighbour_count", hist);
    std::vector<double> rr(hist.size());
    for (std::size_t k = 0; k < rr.size(); ++k) rr[k] = (static_cast<double>(k) + 1) * rmax_ / bins_;
    out.vector("neighbour_count_r", rr);
    // bond order
    std::array<std::complex<double>, M> tot{};
    double nbt = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (int m = 0; m < M; ++m) tot[static_cast<std::size_t>(m)] += qlm[i][static_cast<std::size_t>(m)];
      nbt += nb[i];
    }
    auto norm = [](const std::array<std::complex<double>, M>& q, double cnt) {
      if (cnt <= 0) return 0.0;
      if constexpr (D == 3) {
        double s = std::norm(q[0]);
        for (int m = 1; m < M; ++m) s += 2 * std::norm(q[static_cast<std::size_t>(m)]);
        return std::sqrt(4 * kPi / 13 * s) / cnt;
      } else {
        return std::abs(q[0]) / cnt;
      }
    };
    out.scalar("q6_global", norm(tot, nbt));
    double qloc = 0;
    std::vector<double> qi(n);
    for (std::size_t i = 0; i < n; ++i) {
      qi[i] = norm(qlm[i], nb[i]) * nb[i];  // |q_lm(i)| unnormalised by count
      qloc += nb[i] > 0 ? qi[i] / nb[i] : 0.0;
    }
    out.scalar("q6_local", qloc / static_cast<double>(n));
    std::vector<int> solid(n, 0);
    for (auto [i, j] : bonds) {
      if (qi[i] <= 0 || qi[j] <= 0) continue;
      double s;
      if constexpr (D == 3) {
        s = std::real(qlm[i][0] * std::conj(qlm[j][0]));
        for (int m = 1; m < M; ++m)
          s += 2 * std::real(qlm[i][static_cast<std::size_t>(m)] * std::conj(qlm[j][static_cast<std::size_t>(m)]));
        s *= 4 * kPi / 13;
      } else {
        s = std::real(qlm[i][0] * std::conj(qlm[j][0]));
      }
      if (s / (qi[i] * qi[j]) > thr_) {
        ++solid[i];
        ++solid[j];
      }
    }
    double nsolid = 0;
    for (std::size_t i = 0; i < n; ++i) nsolid += solid[i] >= nbonds_ ? 1 : 0;
    out.scalar("crystalline_fraction", nsolid / static_cast<double>(n));
  }

 private:
  double tol_, rmax_;
  int bins_;
  double bond_, thr_;
  int nbonds_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "packing", modmd::Kind::Analyzer, "1.0",
    "packing fraction, contact number, neighbour count within r, minimum gap, Q6/psi6 bond order",
    {modmd::param_float("contact_tolerance", 1e-6, "",
                        "contact if r_ij <= (R_i + R_j)(1 + tolerance)", 0.0, 1.0),
     modmd::positive(modmd::param_float("neighbour_r_max", 2.0, "mean diameter",
                                        "largest r of the neighbour-count curve, in mean diameters")),
     modmd::param_int("neighbour_bins", 100, "points of the neighbour-count curve", 1, 100000),
     modmd::positive(modmd::param_float("bond_cutoff", 1.2, "",
                                        "bond for Q6/psi6 if r_ij < bond_cutoff (R_i + R_j)")),
     modmd::param_float("crystal_threshold", 0.7, "", "normalised q6(i).q6(j) above which a bond is solid-like",
                        -1.0, 1.0),
     modmd::optional_param(modmd::param_int("crystal_bonds", std::nullopt,
                                            "solid-like bonds that make a particle crystalline (default 7 in 3D, 4 in 2D)",
                                            1, 100))},
    modmd::factory2<Packing>(), modmd::factory3<Packing>()})
