// A plane wall for frictional, rotating grains (README.md, docs/granular-friction.md): the
// contact of a grain with the plane through `point` (moving with `velocity`) with unit normal
// `normal` towards the grains is hertz-mindlin's, with the wall as a grain of infinite radius
// and mass (R_eff = R, m_eff = m): overlap delta = R - (x - point) . normal, Hertz normal force
// with Tsuji damping, Mindlin tangential spring with Coulomb friction, optional rolling
// resistance. The springs are kept per particle id (a re-sort does not change them) and go into
// checkpoints.
#include <cmath>
#include <modmd/plugin.hpp>

#include "../common/friction.hpp"

namespace {
using namespace modmd;
using namespace modmd::friction;

template <int D>
class Wall final : public Force<D> {
  static constexpr int H = 2 * D + 1;  // per particle id: xi, rho, the springs' energy

 public:
  explicit Wall(const Params& p)
      : law_(HertzMindlinLaw::from(p)), mu_(p.number("friction")), mu_r_(p.number("rolling_friction")) {
    const auto x0 = p.numbers("point"), n = p.numbers("normal");
    const auto v = p.has("velocity") ? p.numbers("velocity") : std::vector<double>(D, 0.0);
    double len = 0;
    for (int k = 0; k < D; ++k) len += n[static_cast<std::size_t>(k)] * n[static_cast<std::size_t>(k)];
    if (!(len > 0)) throw ParamError("normal", "must not be the zero vector");
    for (int k = 0; k < D; ++k) {
      const auto K = static_cast<std::size_t>(k);
      point_[k] = x0[K];
      normal_[k] = n[K] / std::sqrt(len);
      velocity_[k] = v[K];
    }
  }
  Requirements requirements() const override {
    Requirements r;
    r.fields = {fields::radius};
    r.provides = {fields::angular_velocity, fields::torque, "dissipated_energy"};
    return r;
  }
  void setup(const SetupContext<D>& ctx) override { dt_ = ctx.dt; }
  bool has_history() const override { return true; }
  void compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    pass(ctx, req, out, false);
  }
  void accept_and_compute(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out) override {
    pass(ctx, req, out, true);
  }
  void save_state(StateArchive& a) const override { a.put("wall_springs", springs_); }
  void load_state(const StateArchive& a) override { springs_ = a.doubles("wall_springs"); }

 private:
  // Every grain against the wall; accepted: the springs advance and the books of the step.
  void pass(const ForceContext<D>& ctx, const ForceRequest& req, ForceResult& out, bool accepted) {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (springs_.size() < static_cast<std::size_t>(P.next_id()) * H)
      springs_.resize(static_cast<std::size_t>(P.next_id()) * H, 0.0);
    const double h = ctx.step == 0 ? 0.0 : dt_;
    const double* radius = P.field(fields::radius).data();
    const double* w = P.field(fields::angular_velocity).data();
    double* torque = P.field(fields::torque).data();
    double* diss = accepted ? P.field("dissipated_energy").data() : nullptr;
    Vec<D> at = point_;
    for (int k = 0; k < D; ++k) at[k] += velocity_[k] * ctx.time;
    double U = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double* s = springs_.data() + static_cast<std::size_t>(P.id[i]) * H;
      Contact<double, D> c;
      Vec<D> d;
      for (int k = 0; k < D; ++k) d[k] = P.x[i][k] - at[k];
      c.r = dot<D>(d, normal_);
      c.delta = radius[i] - c.r;
      const bool touch = c.delta > 0;
      if (!touch && s[2 * D] == 0.0) continue;  // apart, and no spring left to release
      for (int k = 0; k < D; ++k) {
        c.n[k] = normal_[k];
        c.dv[k] = P.v[i][k] - velocity_[k];
      }
      c.R_eff = c.Ri = radius[i];
      c.Rj = 0;
      c.m_eff = 1.0 / P.inv_mass[i];
      for (int k = 0; k < R<D>; ++k) c.wi[k] = w[R<D> * i + k], c.wj[k] = 0.0;
      c.vn = dot(c.dv, c.n);
      Vector<double, D> xi, rho{};
      for (int k = 0; k < D; ++k) xi[k] = s[k], rho[k] = s[D + k];
      auto r = respond<Turn::keep_length, D>(c, law_.normal(c), mu_, mu_r_, mu_r_ > 0 ? 1.0 : 0.0, xi, rho, accepted, h);
      if (!touch) r = Response<double, D>{};  // the contact opened: its springs are released
      for (int k = 0; k < D; ++k) P.f[i][k] += r.normal * c.n[k] + r.tangential[k];
      for (int k = 0; k < R<D>; ++k) torque[R<D> * i + k] += r.torque_i[k];
      if (req.energy) U += r.elastic_energy + r.springs_energy;
      if (!accepted) continue;
      diss[i] += -h * r.power(c) - (r.springs_energy - s[2 * D]);
      for (int k = 0; k < D; ++k) {
        s[k] = touch ? xi[k] : 0.0;
        s[D + k] = touch ? rho[k] : 0.0;
      }
      s[2 * D] = r.springs_energy;
    }
    out.energy += U;
  }

  HertzMindlinLaw law_;
  double mu_, mu_r_, dt_ = 0;
  Vec<D> point_{}, normal_{}, velocity_{};
  std::vector<double> springs_;  // H per particle id
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "wall", modmd::Kind::Force, "1.0",
    "plane wall with hertz-mindlin contacts (friction, rolling resistance, torques) for grains",
    modmd::friction::joined(
        modmd::friction::joined(
            {modmd::param_floats("point", std::nullopt, "length", "a point of the plane (at time 0)", -1),
             modmd::param_floats("normal", std::nullopt, "", "normal of the plane, towards the grains", -1),
             modmd::optional_param(modmd::param_floats("velocity", std::nullopt, "length/time",
                                                       "velocity of the wall (default 0)", -1))},
            modmd::friction::material_params()),
        modmd::friction::friction_params()),
    modmd::factory2<Wall>(), modmd::factory3<Wall>()})
