// Minkowski functionals of the union of balls (discs) of radius R on the particle centres, exact
// to floating point (union_geometry.hpp), for a list of radii in one pass; the normalised
// functionals phi_nu, the effective functionals vbar_nu (inversion of the Boolean-model
// formulas), their Gaussian (two-point) approximation from the configuration's g(r), and the
// Boolean-model curves. Conventions: docs/minkowski.md.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <modmd/plugin.hpp>

#include "union_geometry.hpp"

namespace {
using namespace modmd;
namespace mk = modmd::minkowski;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <int D>
class Minkowski final : public Analyzer<D> {
  static constexpr int F = D + 1;  // number of functionals

 public:
  explicit Minkowski(const Params& p)
      : add_radius_(p.boolean("add_particle_radius")),
        start_(static_cast<std::uint64_t>(p.integer("start"))),
        bins_(static_cast<std::size_t>(p.integer("g_bins"))) {
    if (p.has("radii")) {
      radii_ = p.numbers("radii");
      if (radii_.empty()) throw ParamError("radii", "needs at least one radius");
      for (double r : radii_)
        if (!(r >= 0) || !std::isfinite(r)) throw ParamError("radii", "radii must be finite and >= 0");
    } else {
      const double a = p.number("r_start"), b = p.number("r_stop");
      const auto n = static_cast<std::size_t>(p.integer("r_count"));
      if (!(b >= a)) throw ParamError("r_stop", "must be >= r_start");
      for (std::size_t i = 0; i < n; ++i)
        radii_.push_back(n == 1 ? a : a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1));
      if (n > 1) radii_.back() = b;
    }
  }

  Requirements requirements() const override {
    Requirements r;
    if (add_radius_) r.fields.push_back(fields::radius);
    return r;
  }

  void setup(const SetupContext<D>& ctx) override {
    periodic_all_ = true;
    half_ = std::numeric_limits<double>::infinity();
    for (int k = 0; k < D; ++k) {
      periodic_all_ = periodic_all_ && ctx.box.periodic(k);
      half_ = std::min(half_, 0.5 * ctx.box.length(k));
    }
    // g(r) up to 2 R_max (where the Gaussian approximation needs it), at most half the box
    const double rmax = *std::max_element(radii_.begin(), radii_.end());
    g_rmax_ = std::min(2.0 * rmax + 1e-12, half_);
    if (!(g_rmax_ > 0)) g_rmax_ = half_;
    g_sum_.assign(bins_, 0.0);
  }

  void sample(const SampleContext<D>& ctx, ObservableSink& out) override {
    if (ctx.step < start_) return;
    const auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (n == 0) return;
    std::vector<double> radii = radii_;
    bool unequal = false;
    std::vector<double> prad;
    if (add_radius_) {
      prad = P.field(fields::radius);
      const double r0 = prad[0];
      for (double r : prad)
        if (std::fabs(r - r0) > 1e-12 * std::max(1.0, std::fabs(r0))) unequal = true;
      if (!unequal)
        for (double& r : radii) r += r0;
    }
    double mean_rad = 0;  // unequal radii: vbar relative to a ball of radius R + <radius_i>
    if (unequal)
      for (double pr : prad) mean_rad += pr / static_cast<double>(n);
    const Vec<D>& L = ctx.box.lengths();
    const double vol_box = ctx.box.volume(), rho = static_cast<double>(n) / vol_box;
    std::vector<std::array<double, F>> raw(radii.size());
    if constexpr (D == 3) {
      std::vector<std::array<double, 3>> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = {P.x[i][0], P.x[i][1], P.x[i][2]};
      const auto f = unequal ? mk::union_of_balls_radii(x, prad, {L[0], L[1], L[2]}, ctx.box.periodic(), radii)
                             : mk::union_of_balls(x, {L[0], L[1], L[2]}, ctx.box.periodic(), radii);
      for (std::size_t r = 0; r < radii.size(); ++r) raw[r] = {f[r].volume, f[r].area, f[r].mean_curvature, f[r].euler};
    } else {
      std::vector<std::array<double, 2>> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = {P.x[i][0], P.x[i][1]};
      const auto f = unequal ? mk::union_of_discs_radii(x, prad, {L[0], L[1]}, ctx.box.periodic(), radii)
                             : mk::union_of_discs(x, {L[0], L[1]}, ctx.box.periodic(), radii);
      for (std::size_t r = 0; r < radii.size(); ++r) raw[r] = {f[r].area, f[r].perimeter, f[r].euler};
    }
    // per sample: raw functionals, phi_nu, densities, vbar_nu
    std::vector<std::array<double, F>> phi(radii.size()), dens(radii.size()), vbar(radii.size());
    for (std::size_t r = 0; r < radii.size(); ++r) {
      for (int nu = 0; nu < F; ++nu) {
        double m1 = D == 3 ? mk::mnu_ball(nu, radii[r]) : mk::mnu_disc(nu, radii[r]);
        if (unequal) {  // the mean single-grain value over the particles
          m1 = 0;
          for (double pr : prad)
            m1 += (D == 3 ? mk::mnu_ball(nu, pr + radii[r]) : mk::mnu_disc(nu, pr + radii[r])) / static_cast<double>(n);
        }
        phi[r][nu] = m1 > 0 ? raw[r][nu] / (static_cast<double>(n) * m1) : kNaN;
        dens[r][nu] = raw[r][nu] / vol_box;
      }
      vbar[r] = effective(rho, radii[r] + mean_rad, dens[r]);
    }
    static const char* names3[] = {"volume", "area", "mean_curvature", "euler"};
    static const char* names2[] = {"area", "perimeter", "euler"};
    static const char* units3[] = {"length^3", "length^2", "length", ""};
    static const char* units2[] = {"length^2", "length", ""};
    std::vector<double> col(radii.size());
    out.vector("minkowski_radius", radii, "length");
    for (int nu = 0; nu < F; ++nu) {
      for (std::size_t r = 0; r < radii.size(); ++r) col[r] = raw[r][nu];
      out.vector(std::string("minkowski_") + (D == 3 ? names3[nu] : names2[nu]), col, D == 3 ? units3[nu] : units2[nu]);
    }
    for (int nu = 0; nu < F; ++nu) {
      for (std::size_t r = 0; r < radii.size(); ++r) col[r] = phi[r][nu];
      out.vector("minkowski_phi" + std::to_string(nu), col);
      for (std::size_t r = 0; r < radii.size(); ++r) col[r] = vbar[r][nu];
      out.vector("minkowski_vbar" + std::to_string(nu), col);
    }
    samples_phi_.push_back(phi);
    samples_dens_.push_back(dens);
    samples_vbar_.push_back(vbar);
    rho_.push_back(rho);
    radii_used_ = radii;
    mean_rad_ = mean_rad;
    const std::vector<double> g = accumulate_g(ctx);
    // the Gaussian approximation from this configuration's own g(r)
    if (!g.empty()) {
      const double dr = g_rmax_ / static_cast<double>(bins_);
      for (int nu = 0; nu < F; ++nu) {
        for (std::size_t r = 0; r < radii.size(); ++r) col[r] = mk::gaussian_ratio(D, nu, rho, radii[r], g, dr) - 1.0;
        out.vector("minkowski_vbar" + std::to_string(nu) + "_gauss_sample", col);
      }
    }
  }

  // Checkpoints: the accumulated g(r) and every sample's functionals (finish() averages them).
  void save_state(StateArchive& a) const override {
    a.put("g_sum", g_sum_);
    a.put_count("g_samples", g_samples_);
    a.put("radii_used", radii_used_);
    a.put_number("mean_particle_radius", mean_rad_);
    a.put("rho", rho_);
    auto flat = [&](const std::vector<std::vector<std::array<double, F>>>& v) {
      std::vector<double> out;
      for (const auto& s : v)
        for (const auto& r : s) out.insert(out.end(), r.begin(), r.end());
      return out;
    };
    a.put("phi", flat(samples_phi_));
    a.put("dens", flat(samples_dens_));
    a.put("vbar", flat(samples_vbar_));
  }
  void load_state(const StateArchive& a) override {
    g_sum_ = a.doubles("g_sum");
    g_samples_ = static_cast<std::size_t>(a.count("g_samples"));
    radii_used_ = a.doubles("radii_used");
    mean_rad_ = a.has("mean_particle_radius") ? a.number("mean_particle_radius") : 0.0;
    rho_ = a.doubles("rho");
    const std::size_t nr = radii_used_.size(), ns = rho_.size();
    auto unflat = [&](const std::vector<double>& v, std::vector<std::vector<std::array<double, F>>>& out) {
      if (v.size() != ns * nr * F) throw std::runtime_error("minkowski: malformed checkpoint samples");
      out.assign(ns, std::vector<std::array<double, F>>(nr));
      for (std::size_t i = 0, k = 0; i < ns; ++i)
        for (std::size_t r = 0; r < nr; ++r)
          for (int nu = 0; nu < F; ++nu) out[i][r][nu] = v[k++];
    };
    unflat(a.doubles("phi"), samples_phi_);
    unflat(a.doubles("dens"), samples_dens_);
    unflat(a.doubles("vbar"), samples_vbar_);
  }

  void finish(ObservableSink& out) override {
    const std::size_t ns = samples_phi_.size(), nr = radii_used_.size();
    if (ns == 0) return;
    double rho = 0;
    for (double r : rho_) rho += r / static_cast<double>(ns);
    out.vector("minkowski_radius_final", radii_used_, "length");
    out.scalar("minkowski_samples", static_cast<double>(ns));
    std::vector<double> m(nr), se(nr);
    auto mean_se = [&](auto get) {
      for (std::size_t r = 0; r < nr; ++r) {
        double s = 0, s2 = 0;
        std::size_t k = 0;
        for (std::size_t i = 0; i < ns; ++i) {
          const double v = get(i, r);
          if (!std::isfinite(v)) continue;
          s += v;
          s2 += v * v;
          ++k;
        }
        m[r] = k ? s / static_cast<double>(k) : kNaN;
        se[r] = k > 1 ? std::sqrt(std::max(0.0, (s2 - s * s / static_cast<double>(k)) / static_cast<double>(k - 1)) /
                                  static_cast<double>(k))
                      : kNaN;
      }
    };
    for (int nu = 0; nu < F; ++nu) {
      const std::string sfx = std::to_string(nu);
      mean_se([&](std::size_t i, std::size_t r) { return samples_phi_[i][r][nu]; });
      out.vector("minkowski_phi" + sfx + "_mean", m);
      out.vector("minkowski_phi" + sfx + "_se", se);
      // invert, then average
      mean_se([&](std::size_t i, std::size_t r) { return samples_vbar_[i][r][nu]; });
      out.vector("minkowski_vbar" + sfx + "_invert_then_average", m);
      out.vector("minkowski_vbar" + sfx + "_invert_then_average_se", se);
    }
    // average, then invert (jackknife standard errors)
    std::vector<std::array<double, F>> all(nr), se_all(nr), jk_all(nr);
    for (std::size_t r = 0; r < nr; ++r) {
      std::array<double, F> mean_d{};
      for (std::size_t i = 0; i < ns; ++i)
        for (int nu = 0; nu < F; ++nu) mean_d[nu] += samples_dens_[i][r][nu] / static_cast<double>(ns);
      all[r] = effective(rho, radii_used_[r] + mean_rad_, mean_d);
      std::array<double, F> s{}, s2{};
      if (ns > 1) {
        for (std::size_t i = 0; i < ns; ++i) {
          std::array<double, F> d;
          for (int nu = 0; nu < F; ++nu)
            d[nu] = (mean_d[nu] * static_cast<double>(ns) - samples_dens_[i][r][nu]) / static_cast<double>(ns - 1);
          const double rho_i = (rho * static_cast<double>(ns) - rho_[i]) / static_cast<double>(ns - 1);
          const auto e = effective(rho_i, radii_used_[r] + mean_rad_, d);
          for (int nu = 0; nu < F; ++nu) {
            s[nu] += e[nu];
            s2[nu] += e[nu] * e[nu];
          }
        }
        for (int nu = 0; nu < F; ++nu) {
          const double mm = s[nu] / static_cast<double>(ns);
          se_all[r][nu] = std::sqrt(std::max(0.0, s2[nu] / static_cast<double>(ns) - mm * mm) * static_cast<double>(ns - 1));
          // jackknife bias correction: ns theta - (ns - 1) <theta_(i)>
          jk_all[r][nu] = static_cast<double>(ns) * all[r][nu] - static_cast<double>(ns - 1) * mm;
        }
      } else {
        se_all[r].fill(kNaN);
        jk_all[r].fill(kNaN);
      }
    }
    // Gaussian approximation from the averaged g(r); Boolean model at the mean density
    const double dr = g_rmax_ / static_cast<double>(bins_);
    std::vector<double> g(bins_), gr(bins_);
    for (std::size_t b = 0; b < bins_; ++b) {
      g[b] = g_samples_ ? g_sum_[b] / static_cast<double>(g_samples_) : 1.0;
      gr[b] = dr * (static_cast<double>(b) + 0.5);
    }
    out.vector("minkowski_g", g);
    out.vector("minkowski_g_r", gr, "length");
    for (int nu = 0; nu < F; ++nu) {
      const std::string sfx = std::to_string(nu);
      for (std::size_t r = 0; r < nr; ++r) {
        m[r] = all[r][nu];
        se[r] = se_all[r][nu];
      }
      out.vector("minkowski_vbar" + sfx + "_average_then_invert", m);
      out.vector("minkowski_vbar" + sfx + "_average_then_invert_se", se);
      for (std::size_t r = 0; r < nr; ++r) m[r] = jk_all[r][nu];
      out.vector("minkowski_vbar" + sfx + "_average_then_invert_jackknife", m);
      for (std::size_t r = 0; r < nr; ++r)
        m[r] = periodic_all_ ? mk::gaussian_ratio(D, nu, rho, radii_used_[r], g, dr) - 1.0 : kNaN;
      out.vector("minkowski_vbar" + sfx + "_gauss", m);
      for (std::size_t r = 0; r < nr; ++r)
        m[r] = D == 3 ? mk::boolean_phi3(nu, rho, radii_used_[r]) : mk::boolean_phi2(nu, rho, radii_used_[r]);
      out.vector("minkowski_boolean_phi" + sfx, m);
    }
    // the Gaussian approximation uses g only up to half the box: from there on it is truncated
    out.scalar("minkowski_gauss_valid_up_to", 0.5 * g_rmax_, "length");
  }

 private:
  // vbar_nu = Mbar_nu / M_nu(ball) - 1 (chi: Mbar_D - 1)
  static std::array<double, F> effective(double rho, double R, const std::array<double, F>& d) {
    std::array<double, F> out;
    if constexpr (D == 3) {
      const auto e = mk::effective3(rho, R, d[0], d[1], d[2], d[3]);
      for (int nu = 0; nu < F; ++nu) out[nu] = e[nu] - 1.0;
    } else {
      const auto e = mk::effective2(rho, R, d[0], d[1], d[2]);
      for (int nu = 0; nu < F; ++nu) out[nu] = e[nu] - 1.0;
    }
    return out;
  }

  // adds this sample's g(r) to the average and returns it (empty: not periodic, or N < 2)
  std::vector<double> accumulate_g(const SampleContext<D>& ctx) {
    if (!periodic_all_) return {};
    const auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (n < 2) return {};
    const double r2max = g_rmax_ * g_rmax_, inv_dr = static_cast<double>(bins_) / g_rmax_;
    std::vector<double> h(bins_, 0.0);
    for (std::size_t i = 0; i + 1 < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        Vec<D> d;
        for (int k = 0; k < D; ++k) d[k] = P.x[i][k] - P.x[j][k];
        ctx.box.minimum_image(d);
        double r2 = 0;
        for (int k = 0; k < D; ++k) r2 += d[k] * d[k];
        if (r2 >= r2max) continue;
        const auto b = static_cast<std::size_t>(std::sqrt(r2) * inv_dr);
        if (b < bins_) h[b] += 1.0;
      }
    const double rho1 = static_cast<double>(n - 1) / ctx.box.volume(), dr = g_rmax_ / static_cast<double>(bins_);
    for (std::size_t b = 0; b < bins_; ++b) {
      const double r0 = dr * static_cast<double>(b), r1 = r0 + dr;
      const double vb = D == 3 ? 4.0 / 3.0 * M_PI * (r1 * r1 * r1 - r0 * r0 * r0) : M_PI * (r1 * r1 - r0 * r0);
      h[b] = 2.0 * h[b] / (static_cast<double>(n) * rho1 * vb);
      g_sum_[b] += h[b];
    }
    ++g_samples_;
    return h;
  }

  std::vector<double> radii_, radii_used_;
  double mean_rad_ = 0;  // unequal radii: <radius_i>, vbar is relative to a grain of radius R + <radius_i>
  bool add_radius_;
  std::uint64_t start_;
  std::size_t bins_;
  bool periodic_all_ = true;
  double half_ = 0, g_rmax_ = 0;
  std::vector<double> g_sum_;
  std::size_t g_samples_ = 0;
  std::vector<std::vector<std::array<double, F>>> samples_phi_, samples_dens_, samples_vbar_;
  std::vector<double> rho_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "minkowski", modmd::Kind::Analyzer, "1.0",
    "exact Minkowski functionals of the union of balls (discs) of radius R on the particles, for many R; phi_nu, "
    "effective functionals, Gaussian approximation, Boolean model",
    {modmd::optional_param(modmd::param_floats("radii", std::nullopt, "length",
                                               "explicit list of radii R (overrides r_start/r_stop/r_count)", 0)),
     modmd::param_float("r_start", 0.05, "length", "first radius of the range (included)", 0.0),
     modmd::param_float("r_stop", 2.0, "length", "last radius of the range (included)", 0.0),
     modmd::param_int("r_count", 40, "number of radii, equally spaced from r_start to r_stop", 1, 100000),
     modmd::param_bool("add_particle_radius", false,
                       "use radius_i + R (the particle's own radius plus the dilation; unequal radii: one power "
                       "diagram (regular triangulation) per radius, 2D and 3D)"),
     modmd::param_int("g_bins", 400, "bins of the g(r) used by the Gaussian approximation (0 .. min(2 R_max, L/2))",
                      1, 1000000),
     modmd::param_int("start", 0, "first step that is sampled (skip the equilibration)", 0)},
    modmd::factory2<Minkowski>(), modmd::factory3<Minkowski>()})
