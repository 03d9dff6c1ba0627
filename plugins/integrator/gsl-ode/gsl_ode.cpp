// gsl-ode: the GNU Scientific Library's adaptive ODE driver (gsl_odeiv2) on y = (x, v),
// y' = (v, f(x)/m), as a high-accuracy reference integrator. Each modmd step dt is one call of
// gsl_odeiv2_driver_apply from t to t + dt: the driver takes as many internal steps as its error
// control (|err_i| <= abs_tol + rel_tol |y_i|) needs. Every right-hand-side evaluation inside the
// driver is a Stage::Trial force evaluation; after the driver has reached t + dt the state is
// copied back and evaluated once more with Stage::Final (forces with history commit there, once
// per modmd step). The driver keeps its step size (and msadams its history) between modmd steps;
// it is reset when something outside the integrator changed the velocities (a thermostat) or the
// particles were resized or reordered.
//
// Positions may be wrapped into the box during any evaluation, so the particle positions follow
// the ODE state by increments (x += y - y_last), never by assignment: GSL's state stays continuous
// while the particles keep the pipeline's wrapped frame.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <modmd/plugin.hpp>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace {
using namespace modmd;

const gsl_odeiv2_step_type* stepper_type(const std::string& s) {
  if (s == "rk8pd") return gsl_odeiv2_step_rk8pd;
  if (s == "rkf45") return gsl_odeiv2_step_rkf45;
  return gsl_odeiv2_step_msadams;
}

template <int D>
class GslOde final : public Integrator<D> {
 public:
  explicit GslOde(const Params& p)
      : dt_(p.number("dt")),
        type_(stepper_type(p.string("stepper"))),
        abs_(p.number("abs_tol")),
        rel_(p.number("rel_tol")),
        hstart_(p.has("hstart") ? p.number("hstart") : 0.0),
        nmax_(static_cast<unsigned long>(p.integer("max_substeps"))) {
    if (abs_ == 0.0 && rel_ == 0.0) throw ParamError("rel_tol", "abs_tol and rel_tol cannot both be 0");
    gsl_set_error_handler_off();  // report failures as status codes, never abort()
  }
  ~GslOde() override { release(); }
  GslOde(const GslOde&) = delete;
  GslOde& operator=(const GslOde&) = delete;

  double dt() const override { return dt_; }
  // No particles (`modmd validate` of a large scene, Initializer::plan): GSL refuses a system of
  // dimension 0; step() allocates once there are particles.
  void setup(const SetupContext<D>& ctx) override {
    if (ctx.particles.size() > 0) allocate(ctx.particles);
  }

  void step(StepContext<D>& ctx) override {
    auto& P = ctx.particles;
    const std::size_t n = P.size();
    if (!driver_ || y_.size() != 2 * D * n || generation_ != P.generation()) {
      allocate(P);
    } else {
      // A thermostat (or anything else) changed the velocities since the last step: restart.
      const double* v = P.v.data()->data();
      if (std::memcmp(v, y_.data() + D * n, D * n * sizeof(double)) != 0) {
        std::memcpy(y_.data() + D * n, v, D * n * sizeof(double));
        gsl_odeiv2_driver_reset(driver_);
      }
    }
    ctx_ = &ctx;
    const double t1 = t_ + dt_;
    const int status = gsl_odeiv2_driver_apply(driver_, &t_, t1, y_.data());
    ctx_ = nullptr;
    if (status != GSL_SUCCESS)
      throw std::runtime_error(std::string("gsl_odeiv2_driver_apply failed: ") + gsl_strerror(status) +
                               (status == GSL_EMAXITER ? " (more than max_substeps internal steps in one dt)" : ""));
    t_ = t1;
    load(P, y_.data());
    ctx.forces.evaluate(Stage::Final);
  }

 private:
  // Moves the particles to the ODE state y (positions by increments, velocities by assignment).
  void load(Particles<D>& P, const double* y) {
    const std::size_t m = D * P.size();
    double* x = P.x.data()->data();
    double* v = P.v.data()->data();
    double* last = last_.data();
    for (std::size_t i = 0; i < m; ++i) {
      x[i] += y[i] - last[i];
      last[i] = y[i];
    }
    std::memcpy(v, y + m, m * sizeof(double));
  }

  static int rhs(double, const double y[], double dydt[], void* self) {
    auto* me = static_cast<GslOde*>(self);
    auto& P = me->ctx_->particles;
    const std::size_t n = P.size(), m = D * n;
    me->load(P, y);
    me->ctx_->forces.evaluate(Stage::Trial);
    std::memcpy(dydt, y + m, m * sizeof(double));
    const double* im = P.inv_mass.data();
    const Vec<D>* f = P.f.data();
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) dydt[m + D * i + static_cast<std::size_t>(k)] = im[i] * f[i][k];
    return GSL_SUCCESS;
  }

  void allocate(const Particles<D>& P) {
    release();
    const std::size_t n = P.size(), m = D * n;
    y_.resize(2 * m);
    last_.resize(m);
    std::memcpy(y_.data(), P.x.data()->data(), m * sizeof(double));
    std::memcpy(y_.data() + m, P.v.data()->data(), m * sizeof(double));
    std::memcpy(last_.data(), y_.data(), m * sizeof(double));
    generation_ = P.generation();
    sys_ = gsl_odeiv2_system{&GslOde::rhs, nullptr, 2 * m, this};
    driver_ = gsl_odeiv2_driver_alloc_y_new(&sys_, type_, hstart_ > 0 ? hstart_ : 0.1 * dt_, abs_, rel_);
    if (!driver_) throw std::runtime_error("gsl_odeiv2_driver_alloc_y_new failed");
    if (nmax_ > 0) gsl_odeiv2_driver_set_nmax(driver_, nmax_);
  }
  void release() {
    if (driver_) gsl_odeiv2_driver_free(driver_);
    driver_ = nullptr;
  }

  double dt_;
  const gsl_odeiv2_step_type* type_;
  double abs_, rel_, hstart_;
  unsigned long nmax_;
  gsl_odeiv2_system sys_{};
  gsl_odeiv2_driver* driver_ = nullptr;
  std::vector<double> y_, last_;
  std::uint64_t generation_ = 0;
  double t_ = 0;
  StepContext<D>* ctx_ = nullptr;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "gsl-ode", modmd::Kind::Integrator, "1.0",
    "GSL odeiv2 adaptive driver (rk8pd, rkf45, msadams) on (x, v): the high-accuracy reference",
    {modmd::positive(modmd::param_float("dt", std::nullopt, "time",
                                        "output step: the driver is called once per dt and takes adaptive internal "
                                        "steps inside it")),
     modmd::param_string("stepper", std::string("rk8pd"),
                         "GSL stepper: rk8pd (Prince-Dormand 8(9)), rkf45 (Runge-Kutta-Fehlberg 4(5)), msadams "
                         "(variable-order Adams, orders 1-12)",
                         {"rk8pd", "rkf45", "msadams"}),
     modmd::param_float("abs_tol", 1e-12, "", "absolute error tolerance per internal step (units of x and v)", 0.0),
     modmd::param_float("rel_tol", 1e-12, "", "relative error tolerance per internal step", 0.0),
     modmd::optional_param(modmd::positive(
         modmd::param_float("hstart", std::nullopt, "time", "first internal step (default dt / 10)"))),
     modmd::param_int("max_substeps", 1000000, "most internal steps per dt before the run fails (0: no limit)", 0)},
    modmd::factory2<GslOde>(), modmd::factory3<GslOde>()})
