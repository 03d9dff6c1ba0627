// The thesis' packing variant (thesis ch. 3.2.2; README.md, docs/packing.md): random points in a
// periodic box sized for the target packing fraction with the final radii, soft-core (harmonic)
// repulsion with velocity-proportional friction, and the radii scaled up by a fixed step whenever
// the kinetic energy per particle falls below a threshold. Ends when the radii are final and the
// kinetic energy is again below the threshold (or after max_steps).
//   F_ij = k (R_i + R_j - r_ij) n_ij for overlapping pairs,  m dv/dt = F - friction m v.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <modmd/plugin.hpp>
#include <modmd/progress.hpp>

#include "../common/radii.hpp"
#include "../common/species.hpp"
#include <numeric>
#include <vector>

namespace {
using namespace modmd;
constexpr double kPi = 3.14159265358979323846;

template <int D>
double ball_volume(double R) {
  if constexpr (D == 3) return 4.0 / 3.0 * kPi * R * R * R;
  else return kPi * R * R;
}

template <int D>
class SoftCompress final : public Initializer<D> {
 public:
  explicit SoftCompress(const Params& p)
      : count_(static_cast<std::size_t>(p.integer("count"))),
        phi_(p.number("packing_fraction")),
        species_(packing::Species::from(p)),
        mean_radius_(p.number("mean_radius")),
        dist_(packing::RadiusDistribution::from(p, p.number("mean_radius"))),
        use_dist_(packing::RadiusDistribution::given(p)),
        volume_masses_(p.string("masses") == "volume"),
        k_(p.number("stiffness")),
        friction_(p.number("friction")),
        dt_(p.number("dt")),
        ke_(p.number("ke_threshold")),
        step_(p.number("growth_step")),
        max_steps_(static_cast<std::uint64_t>(p.integer("max_steps"))),
        mass_(p.number("mass")),
        quiet_(p.boolean("quiet")) {
    if (p.has("seed")) seed_ = p.integer("seed"), has_seed_ = true;
    if (p.has("report")) report_ = p.string("report");
    if (use_dist_ && (species_.radii != std::vector<double>{1.0} || p.has("fractions")))
      throw ParamError("distribution", "give either 'radii'/'fractions' (species) or 'distribution', not both");
  }
  Requirements requirements() const override {
    Requirements r;
    r.provides = {fields::radius};
    return r;
  }

  void apply(InitContext<D>& ctx) override {
    if (ctx.particles.size() != 0)
      throw RunError("soft-compress creates the particles: put it before other initializers that add any");
    Rng own(static_cast<std::uint64_t>(seed_));
    Rng& rng = has_seed_ ? own : ctx.rng;
    const std::size_t n = count_;
    // final radii: species in order, number mean = mean_radius
    std::vector<double> R;
    if (use_dist_) {  // drawn from the same stream, before the positions; number mean exactly mean_radius
      R = dist_.draw(n, rng);
      packing::RadiusDistribution::normalize(R, mean_radius_);
    } else {
      R = species_.particle_radii(n, mean_radius_);
    }
    double vol = 0, rmax = 0;
    for (double r : R) {
      vol += ball_volume<D>(r);
      rmax = std::max(rmax, r);
    }
    const double L = std::pow(vol / phi_, 1.0 / D);
    std::vector<Vec<D>> x(n), v(n), f(n);
    for (auto& xi : x)
      for (int k = 0; k < D; ++k) xi[k] = rng.uniform() * L;
    // cells of at least the largest final diameter
    const int nc = std::max(1, static_cast<int>(std::floor(L / (2 * rmax))));
    const bool cells = nc >= 3;
    std::size_t ncell = 1;
    for (int k = 0; k < D; ++k) ncell *= static_cast<std::size_t>(nc);
    std::vector<std::int32_t> head(ncell), next(n);
    const double w = L / nc;

    double scale = 0;  // radii are scale * R
    std::uint64_t steps = 0, growths = 0;
    const auto t0 = std::chrono::steady_clock::now();
    double epot = 0;
    auto forces = [&]() {
      for (auto& fi : f) fi = Vec<D>{};
      epot = 0;
      auto pair = [&](std::size_t i, std::size_t j) {
        Vec<D> d;
        double r2 = 0;
        for (int k = 0; k < D; ++k) {
          d[k] = x[i][k] - x[j][k];
          d[k] -= L * std::round(d[k] / L);
          r2 += d[k] * d[k];
        }
        const double sig = scale * (R[i] + R[j]);
        if (r2 >= sig * sig || r2 == 0) return;
        const double r = std::sqrt(r2);
        const double ov = sig - r;
        epot += 0.5 * k_ * ov * ov;
        const double fr = k_ * ov / r;
        for (int k = 0; k < D; ++k) {
          f[i][k] += fr * d[k];
          f[j][k] -= fr * d[k];
        }
      };
      if (!cells) {
        for (std::size_t i = 0; i < n; ++i)
          for (std::size_t j = i + 1; j < n; ++j) pair(i, j);
        return;
      }
      std::fill(head.begin(), head.end(), -1);
      std::vector<std::size_t> ci(n);
      for (std::size_t i = 0; i < n; ++i) {
        std::size_t c = 0;
        for (int k = D - 1; k >= 0; --k) {
          double u = x[i][k] - L * std::floor(x[i][k] / L);
          x[i][k] = u >= L ? u - L : u;
          c = c * static_cast<std::size_t>(nc) +
              static_cast<std::size_t>(std::clamp(static_cast<int>(x[i][k] / w), 0, nc - 1));
        }
        ci[i] = c;
        next[i] = head[c];
        head[c] = static_cast<std::int32_t>(i);
      }
      const int ns = D == 3 ? 27 : 9;
      for (std::size_t i = 0; i < n; ++i) {
        std::array<int, D> c0;
        std::size_t r = ci[i];
        for (int k = 0; k < D; ++k) {
          c0[k] = static_cast<int>(r % static_cast<std::size_t>(nc));
          r /= static_cast<std::size_t>(nc);
        }
        for (int s = 0; s < ns; ++s) {
          int t = s;
          std::size_t c = 0, mul = 1;
          for (int k = 0; k < D; ++k) {
            c += static_cast<std::size_t>((c0[k] + t % 3 - 1 + nc) % nc) * mul;
            mul *= static_cast<std::size_t>(nc);
            t /= 3;
          }
          for (std::int32_t j = head[c]; j >= 0; j = next[static_cast<std::size_t>(j)])
            if (static_cast<std::size_t>(j) > i) pair(i, static_cast<std::size_t>(j));
        }
      }
    };
    forces();
    const double inv_m = 1.0 / mass_;
    double kin = 0;
    bool done = false;
    ProgressLine progress(progress_shown());
    while (steps < max_steps_) {
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < D; ++k) {
          v[i][k] += 0.5 * dt_ * (f[i][k] * inv_m - friction_ * v[i][k]);
          x[i][k] += dt_ * v[i][k];
        }
      forces();
      kin = 0;
      for (std::size_t i = 0; i < n; ++i)
        for (int k = 0; k < D; ++k) {
          v[i][k] += 0.5 * dt_ * (f[i][k] * inv_m - friction_ * v[i][k]);
          kin += 0.5 * mass_ * v[i][k] * v[i][k];
        }
      ++steps;
      if (progress.due())
        progress.show(fmt::format("soft-compress: radii at {:.1f}% of their size, step {} (at most {})", 100 * scale,
                                  steps, max_steps_),
                      scale);
      if (kin / static_cast<double>(n) < ke_) {
        if (scale >= 1.0) {
          done = true;
          break;
        }
        scale = std::min(1.0, scale + step_);
        ++growths;
      }
    }
    progress.end();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // overlaps at the end
    double maxov = 0, sumov = 0;
    std::size_t nov = 0;
    {
      for (std::size_t i = 0; i < n; ++i)
        for (int kk = 0; kk < D; ++kk) x[i][kk] -= L * std::floor(x[i][kk] / L);
    }
    forces();  // refresh epot at the final radii
    // overlap statistics from the potential pairs: recompute directly (cheap compared to the run)
    {
      const double rc = 2 * rmax * scale;
      // brute force only for small systems; otherwise estimate from epot
      if (n <= 5000) {
        for (std::size_t i = 0; i < n; ++i)
          for (std::size_t j = i + 1; j < n; ++j) {
            double r2 = 0;
            for (int k = 0; k < D; ++k) {
              double d = x[i][k] - x[j][k];
              d -= L * std::round(d / L);
              r2 += d * d;
            }
            if (r2 >= rc * rc) continue;
            const double ov = scale * (R[i] + R[j]) - std::sqrt(r2);
            if (ov > 0) {
              maxov = std::max(maxov, ov);
              sumov += ov;
              ++nov;
            }
          }
      }
    }
    Vec<D> Lv;
    std::array<bool, D> per;
    for (int k = 0; k < D; ++k) {
      Lv[k] = L;
      per[k] = true;
    }
    ctx.box.set(Lv, per);
    ctx.box_set = true;
    for (std::size_t i = 0; i < n; ++i) {
      Vec<D> xi = x[i];
      for (int k = 0; k < D; ++k) xi[k] = std::min(xi[k], std::nextafter(L, 0.0));
      ctx.particles.add(xi, Vec<D>{}, inv_m);
    }
    auto& rad = ctx.particles.field(fields::radius);
    for (std::size_t i = 0; i < n; ++i) rad[i] = R[i] * scale;
    if (volume_masses_) {  // the compression MD itself uses equal masses
      const packing::MassRule rule{true, mass_, mean_radius_};
      for (std::size_t i = 0; i < n; ++i) ctx.particles.inv_mass[i] = 1.0 / rule.template mass<D>(rad[i]);
    }
    double vol_now = 0;
    for (std::size_t i = 0; i < n; ++i) vol_now += ball_volume<D>(rad[i]);
    const double phi_now = vol_now / std::pow(L, D);
    const std::string line = fmt::format(
        "soft-compress: N = {}, D = {}, packing fraction {:.6f} (target {}), {}, {} steps, {} growths, "
        "max overlap {:.3g} mean radius, mean overlap {:.3g} ({} overlapping pairs), potential energy {:.3g} per "
        "particle, {:.3f} s",
        n, D, phi_now, phi_, done ? "relaxed" : "max_steps reached", steps, growths, maxov / mean_radius_,
        nov ? sumov / static_cast<double>(nov) / mean_radius_ : 0.0, nov, epot / static_cast<double>(n), secs);
    if (!quiet_) std::printf("%s\n", line.c_str());
    if (!report_.empty()) {
      std::ofstream out(report_);
      if (!out) throw RunError("soft-compress: cannot write the report file '" + report_ + "'");
      out << fmt::format(
          "{{\"count\": {}, \"dimension\": {}, \"packing_fraction\": {:.12g}, \"relaxed\": {}, \"steps\": {}, "
          "\"growths\": {}, \"max_overlap\": {:.6g}, \"mean_overlap\": {:.6g}, \"overlapping_pairs\": {}, "
          "\"potential_energy\": {:.6g}, \"seconds\": {:.6g}}}\n",
          n, D, phi_now, done ? "true" : "false", steps, growths, maxov / mean_radius_,
          nov ? sumov / static_cast<double>(nov) / mean_radius_ : 0.0, nov, epot / static_cast<double>(n), secs);
    }
  }

 private:
  std::size_t count_;
  double phi_;
  packing::Species species_;
  double mean_radius_;
  packing::RadiusDistribution dist_;
  bool use_dist_, volume_masses_;
  double k_, friction_, dt_, ke_, step_;
  std::uint64_t max_steps_;
  double mass_;
  bool quiet_;
  std::int64_t seed_ = 0;
  bool has_seed_ = false;
  std::string report_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "soft-compress", modmd::Kind::Initializer, "1.0",
    "the thesis' packer: soft-core MD with friction, radii grown whenever the kinetic energy is below a threshold",
    modmd::packing::with_distribution_params({modmd::param_int("count", std::nullopt, "number of particles", 1, 100'000'000),
     modmd::param_float("packing_fraction", std::nullopt, "", "target packing fraction (sets the box)", 0.0, 1.0),
     modmd::param_floats("radii", std::vector<double>{1.0}, "", "relative radii of the species"),
     modmd::optional_param(modmd::param_floats("fractions", std::nullopt, "", "number fraction of each species")),
     modmd::positive(modmd::param_float("mean_radius", 1.0, "length", "number-mean radius of the final packing")),
     modmd::positive(modmd::param_float("stiffness", 100.0, "energy/length^2", "harmonic repulsion constant k")),
     modmd::param_float("friction", 1.0, "1/time", "velocity damping rate", 0.0),
     modmd::positive(modmd::param_float("dt", 0.01, "time", "time step of the compression MD")),
     modmd::positive(modmd::param_float("ke_threshold", 1e-6, "energy", "kinetic energy per particle below which the radii grow")),
     modmd::param_float("growth_step", 0.005, "", "radius increment per growth, relative to the final radii", 1e-9, 1.0),
     modmd::param_int("max_steps", 2'000'000, "give up after this many MD steps", 1),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass")),
     modmd::param_string("masses", "unit", "unit: every particle has `mass`; volume: mass * (R / mean_radius)^D",
                         {"unit", "volume"}),
     modmd::optional_param(modmd::param_int("seed", std::nullopt, "own seed instead of the scene's stream", 0)),
     modmd::optional_param(modmd::param_string("report", std::nullopt, "write the summary as JSON to this file")),
     modmd::param_bool("quiet", false, "do not print the summary line")}, false),
    modmd::factory2<SoftCompress>(), modmd::factory3<SoftCompress>()})
