// `modmd fit TABLE --x KEY --y KEY --model threshold-power [--group KEY...] [--yerr KEY]`:
// y = A (x - x_c)^gamma for x > x_c and 0 below, per group of rows, by GSL's nonlinear least
// squares (gsl_multifit_nlinear, Levenberg-Marquardt) weighted by 1/yerr^2. The start is the best
// point of a grid over (x_c, gamma) with A solved linearly, so the fit does not depend on a guess.
// Standard errors from the covariance (J^T W J)^-1; with errors given they are taken as absolute,
// without (or with --scale-errors) multiplied by sqrt(chi^2/dof). Prints one line per group,
// writes --out CSV of the fits and --plot PNG of data and fits (python3-matplotlib).
// --window E: a fit window near the threshold, relative to it: the rows fitted are the widest set
// of the lowest x (cut-offs at every distinct x, from the largest down) that lies within
// x <= x_c (1 + E) of its own fit's x_c (the rows below x_c all stay in); the search stops at the
// first cut-off whose fit has fewer than 3 distinct x above x_c (or fewer than 4 rows): then no
// window, the fit fails. x_hi: the largest x fitted.
#include <fmt/format.h>
#include <gsl/gsl_blas.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <modmd/error.hpp>

#include <CLI/CLI.hpp>

namespace modmd::app {

namespace {
struct FitArgs {
  std::string table, x, y, yerr, model = "threshold-power", out, plot, title;
  std::vector<std::string> group;
  std::vector<std::string> where;  // KEY=VALUE row filters
  double xmin = -std::numeric_limits<double>::infinity(), xmax = std::numeric_limits<double>::infinity();
  double window = -1;  // < 0: no relative window
  bool scale_errors = false, quiet = false;
} args;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& k) const {
    auto it = std::find(header.begin(), header.end(), k);
    if (it == header.end()) {
      std::string all;
      for (auto& h : header) all += (all.empty() ? "" : ", ") + h;
      throw RunError(fmt::format("no column \"{}\" in the table (columns: {})", k, all));
    }
    return std::size_t(it - header.begin());
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> v;
  std::string cur;
  std::istringstream in(line);
  while (std::getline(in, cur, ',')) v.push_back(cur);
  if (!line.empty() && line.back() == ',') v.emplace_back();
  return v;
}

Table read_csv(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw RunError(file + ": cannot open");
  Table t;
  std::string line;
  if (!std::getline(in, line)) throw RunError(file + ": empty");
  t.header = split(line);
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    auto r = split(line);
    r.resize(t.header.size());
    t.rows.push_back(r);
  }
  return t;
}

double num(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end == s.c_str() ? std::nan("") : v;
}

struct Data {
  std::vector<double> x, y, s;  // s: standard error of y (1 if not given)
};

double model(double x, double xc, double g, double A) { return x > xc ? A * std::pow(x - xc, g) : 0.0; }

int f_fn(const gsl_vector* p, void* d, gsl_vector* f) {
  const Data& D = *static_cast<Data*>(d);
  const double xc = gsl_vector_get(p, 0), g = gsl_vector_get(p, 1), A = gsl_vector_get(p, 2);
  for (std::size_t i = 0; i < D.x.size(); ++i) gsl_vector_set(f, i, (model(D.x[i], xc, g, A) - D.y[i]) / D.s[i]);
  return GSL_SUCCESS;
}

int df_fn(const gsl_vector* p, void* d, gsl_matrix* J) {
  const Data& D = *static_cast<Data*>(d);
  const double xc = gsl_vector_get(p, 0), g = gsl_vector_get(p, 1), A = gsl_vector_get(p, 2);
  for (std::size_t i = 0; i < D.x.size(); ++i) {
    const double u = D.x[i] - xc;
    double dxc = 0, dg = 0, dA = 0;
    if (u > 0) {
      const double pw = std::pow(u, g);
      dA = pw;
      dg = A * pw * std::log(u);
      dxc = -A * g * pw / u;
    }
    gsl_matrix_set(J, i, 0, dxc / D.s[i]);
    gsl_matrix_set(J, i, 1, dg / D.s[i]);
    gsl_matrix_set(J, i, 2, dA / D.s[i]);
  }
  return GSL_SUCCESS;
}

struct Fit {
  double xc = NAN, g = NAN, A = NAN, exc = NAN, eg = NAN, eA = NAN, chi2 = NAN;
  long dof = 0;
  bool ok = false;
  std::string note;
};

// chi^2 at (xc, g) with A solved linearly (A >= 0)
double chi2_linear(const Data& D, double xc, double g, double& A) {
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < D.x.size(); ++i) {
    const double m = model(D.x[i], xc, g, 1.0), w = 1.0 / (D.s[i] * D.s[i]);
    sxy += w * m * D.y[i];
    sxx += w * m * m;
  }
  A = sxx > 0 ? std::max(0.0, sxy / sxx) : 0.0;
  double c = 0;
  for (std::size_t i = 0; i < D.x.size(); ++i) {
    const double r = (model(D.x[i], xc, g, A) - D.y[i]) / D.s[i];
    c += r * r;
  }
  return c;
}

Fit fit_threshold_power(Data D, bool have_errors, bool scale) {
  Fit F;
  const std::size_t n = D.x.size();
  F.dof = long(n) - 3;
  if (n < 4) {
    F.note = "fewer than 4 points";
    return F;
  }
  const double lo = *std::min_element(D.x.begin(), D.x.end()), hi = *std::max_element(D.x.begin(), D.x.end());
  const double span = hi - lo;
  // grid start: x_c from below the data to just below the largest x, gamma in [0.1, 3]
  double best = std::numeric_limits<double>::infinity(), bxc = lo, bg = 1, bA = 1;
  for (int i = 0; i <= 200; ++i) {
    const double xc = lo - 0.5 * span + 1.45 * span * i / 200.0;
    for (int j = 0; j <= 60; ++j) {
      const double g = 0.1 * std::pow(30.0, j / 60.0);
      double A;
      const double c = chi2_linear(D, xc, g, A);
      if (c < best && A > 0) best = c, bxc = xc, bg = g, bA = A;
    }
  }
  gsl_vector* p = gsl_vector_alloc(3);
  gsl_vector_set(p, 0, bxc);
  gsl_vector_set(p, 1, bg);
  gsl_vector_set(p, 2, bA);
  gsl_multifit_nlinear_fdf fdf;
  fdf.f = f_fn;
  fdf.df = df_fn;
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = 3;
  fdf.params = &D;
  gsl_multifit_nlinear_parameters prm = gsl_multifit_nlinear_default_parameters();
  prm.trs = gsl_multifit_nlinear_trs_lm;
  gsl_multifit_nlinear_workspace* w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &prm, n, 3);
  gsl_set_error_handler_off();
  gsl_multifit_nlinear_init(p, &fdf, w);
  int info = 0;
  const int status = gsl_multifit_nlinear_driver(500, 1e-10, 1e-10, 1e-12, nullptr, nullptr, &info, w);
  const gsl_vector* x = gsl_multifit_nlinear_position(w);
  gsl_matrix* cov = gsl_matrix_alloc(3, 3);
  gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w), 0.0, cov);
  const gsl_vector* res = gsl_multifit_nlinear_residual(w);
  double chi2 = 0;
  gsl_blas_ddot(res, res, &chi2);
  F.xc = gsl_vector_get(x, 0);
  F.g = gsl_vector_get(x, 1);
  F.A = gsl_vector_get(x, 2);
  F.chi2 = chi2;
  const double c = (!have_errors || scale) && F.dof > 0 ? std::sqrt(chi2 / double(F.dof)) : 1.0;
  F.exc = c * std::sqrt(gsl_matrix_get(cov, 0, 0));
  F.eg = c * std::sqrt(gsl_matrix_get(cov, 1, 1));
  F.eA = c * std::sqrt(gsl_matrix_get(cov, 2, 2));
  F.ok = status == GSL_SUCCESS && std::isfinite(F.exc);
  if (status != GSL_SUCCESS) F.note = gsl_strerror(status);
  // gamma < 1 with x_c on a data point: the Jacobian diverges there (u^(gamma-1)) and the
  // covariance can collapse (errors ~ 0): then there is no error estimate
  double gap = std::numeric_limits<double>::infinity();
  for (double xi : D.x) gap = std::min(gap, std::fabs(xi - F.xc));
  if (F.g < 1 && gap < 1e-6 * span && !(F.exc > 1e-6 * span)) {
    F.ok = false;
    F.note += (F.note.empty() ? "" : "; ") + std::string("x_c on a data point with gamma < 1: no errors");
  }
  std::size_t above = 0;
  for (double xi : D.x) above += xi > F.xc;
  if (above < 3) F.note += (F.note.empty() ? "" : "; ") + std::string("fewer than 3 points above x_c");
  gsl_matrix_free(cov);
  gsl_multifit_nlinear_free(w);
  gsl_vector_free(p);
  return F;
}

const char* kPlot = R"PY(
import csv, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
data, fits, out, xk, yk, ek, title = sys.argv[1:8]
groups = sys.argv[8:]
rows = list(csv.DictReader(open(data)))
F = list(csv.DictReader(open(fits)))
fig, ax = plt.subplots(figsize=(6.0, 4.2), dpi=110)
for i, f in enumerate(F):
    sel = [r for r in rows if all(r[g] == f[g] for g in groups)]
    x = np.array([float(r[xk]) for r in sel]); y = np.array([float(r[yk]) for r in sel])
    e = np.array([float(r[ek]) for r in sel]) if ek else None
    lab = ", ".join(f"{g} = {f[g]}" for g in groups) or yk
    c = f"C{i % 10}"
    ax.errorbar(x, y, yerr=e, fmt="o", ms=3.5, capsize=2, color=c, label=lab)
    xc, g, A = float(f["x_c"]), float(f["gamma"]), float(f["A"])
    if np.isfinite(xc):
        xs = np.linspace(min(x.min(), xc), x.max(), 300)
        ax.plot(xs, np.where(xs > xc, A * np.clip(xs - xc, 0, None) ** g, 0.0), "-", color=c, lw=1,
                label=f"  $x_c$ = {xc:.3g} $\\pm$ {float(f['x_c_error']):.2g}, $\\gamma$ = {g:.3g} $\\pm$ {float(f['gamma_error']):.2g}")
ax.set_xlabel(xk); ax.set_ylabel(yk); ax.legend(fontsize=6.5)
if title: ax.set_title(title, fontsize=9)
fig.tight_layout(); fig.savefig(out)
)PY";
}  // namespace

CLI::App* add_fit_command(CLI::App& app) {
  FitArgs& a = args;
  auto* c = app.add_subcommand("fit", "fit y = A (x - x_c)^gamma (0 below x_c) to columns of a CSV table, per group");
  c->add_option("table", a.table, "CSV table (e.g. the one `modmd sweep` writes)")->required();
  c->add_option("--x", a.x, "column of x")->required();
  c->add_option("--y", a.y, "column of y")->required();
  c->add_option("--yerr", a.yerr, "column of the standard errors of y (weights 1/yerr^2)");
  c->add_option("--model", a.model, "threshold-power")->capture_default_str();
  c->add_option("--group", a.group, "fit each distinct combination of these columns separately (repeatable)");
  c->add_option("--where", a.where, "only rows with COLUMN=VALUE (repeatable)");
  c->add_option("--xmin", a.xmin, "only rows with x >= XMIN");
  c->add_option("--xmax", a.xmax, "only rows with x <= XMAX");
  c->add_option("--window", a.window,
                 "fit only the lowest x, the widest such set whose fit has all of them at x <= x_c (1 + WINDOW) and "
                 ">= 3 distinct x above x_c")
      ->check(CLI::PositiveNumber);
  c->add_flag("--scale-errors", a.scale_errors, "multiply the standard errors by sqrt(chi^2/dof) also with --yerr");
  c->add_option("--out", a.out, "write the fits as CSV");
  c->add_option("--plot", a.plot, "PNG of data and fits (python3-matplotlib)");
  c->add_option("--title", a.title, "title of the plot");
  c->add_flag("-q,--quiet", a.quiet, "no table on stdout");
  return c;
}

int cmd_fit() {
  const FitArgs& a = args;
  try {
    if (a.model != "threshold-power") throw RunError("--model: only threshold-power is implemented");
    const Table t = read_csv(a.table);
    const std::size_t cx = t.col(a.x), cy = t.col(a.y);
    const std::size_t ce = a.yerr.empty() ? 0 : t.col(a.yerr);
    std::vector<std::size_t> cg;
    for (auto& g : a.group) cg.push_back(t.col(g));
    std::vector<std::pair<std::size_t, std::string>> filters;
    for (auto& w : a.where) {
      const auto eq = w.find('=');
      if (eq == std::string::npos) throw RunError("--where takes COLUMN=VALUE");
      filters.emplace_back(t.col(w.substr(0, eq)), w.substr(eq + 1));
    }
    std::map<std::vector<std::string>, Data> groups;
    std::vector<std::vector<std::string>> order;
    bool have_errors = !a.yerr.empty();
    for (auto& r : t.rows) {
      bool keep = true;
      for (auto& [c, v] : filters) keep = keep && r[c] == v;
      const double x = num(r[cx]), y = num(r[cy]);
      if (!keep || !std::isfinite(x) || !std::isfinite(y) || x < a.xmin || x > a.xmax) continue;
      std::vector<std::string> key;
      for (auto c : cg) key.push_back(r[c]);
      if (!groups.count(key)) order.push_back(key);
      Data& d = groups[key];
      d.x.push_back(x);
      d.y.push_back(y);
      d.s.push_back(have_errors ? num(r[ce]) : 1.0);
    }
    std::ofstream out;
    if (!a.out.empty()) {
      out.open(a.out);
      if (!out) throw RunError(a.out + ": cannot create");
      for (auto& g : a.group) out << g << ",";
      out << "x_c,x_c_error,gamma,gamma_error,A,A_error,chi2,dof,chi2_dof,points,x_hi,note\n";
    }
    if (!a.quiet)
      std::printf("%-28s %8s %8s  %8s %8s  %10s %10s  %9s %4s\n", "group", "x_c", "+-", "gamma", "+-", "A", "+-",
                  "chi2/dof", "n");
    int bad = 0;
    for (auto& key : order) {
      Data d = groups[key];
      // zero or missing errors: the smallest positive error of the group (a point without error is not exact)
      double smin = std::numeric_limits<double>::infinity();
      for (double s : d.s)
        if (s > 0 && std::isfinite(s)) smin = std::min(smin, s);
      for (double& s : d.s)
        if (!(s > 0) || !std::isfinite(s)) s = std::isfinite(smin) ? smin : 1.0;
      Fit F = fit_threshold_power(d, have_errors, a.scale_errors);
      Data used = d;
      double x_hi = *std::max_element(d.x.begin(), d.x.end());
      if (a.window > 0) {
        // self-consistent window: the widest set of the lowest x (cut-offs at every distinct x, from the
        // largest down) whose fit has every fitted row within x <= x_c (1 + E)
        std::vector<double> cuts = d.x;
        std::sort(cuts.begin(), cuts.end());
        cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
        bool found = false;
        for (std::size_t k = cuts.size(); k-- > 0 && !found;) {
          Data w;
          for (std::size_t i = 0; i < d.x.size(); ++i)
            if (d.x[i] <= cuts[k]) w.x.push_back(d.x[i]), w.y.push_back(d.y[i]), w.s.push_back(d.s[i]);
          if (w.x.size() < 4) break;
          Fit G = fit_threshold_power(w, have_errors, a.scale_errors);
          if (!G.ok) continue;
          const double lim = G.xc * (1.0 + a.window);
          // a power law needs at least 3 distinct x above the threshold inside the window
          const auto above = std::size_t(cuts.begin() + long(k) + 1 -
                                         std::upper_bound(cuts.begin(), cuts.begin() + long(k) + 1, G.xc));
          if (above < 3) break;
          if (cuts[k] <= lim) {
            F = G, used = w, x_hi = cuts[k], found = true;
            F.note += (F.note.empty() ? "" : "; ") + fmt::format("window x_c (1 + {}) = {:.4g}: {} of {} rows",
                                                                   a.window, lim, w.x.size(), d.x.size());
          }
        }
        if (!found) {
          F = Fit{};
          F.note = "no self-consistent window";
          x_hi = NAN;
        }
      }
      if (!F.ok) ++bad;
      std::string name;
      for (std::size_t i = 0; i < key.size(); ++i) name += (i ? " " : "") + a.group[i] + "=" + key[i];
      if (name.empty()) name = a.y;
      if (!a.quiet)
        std::printf("%-28s %8.4f %8.4f  %8.4f %8.4f  %10.4g %10.3g  %9.3g %4zu%s%s\n", name.c_str(), F.xc, F.exc, F.g,
                    F.eg, F.A, F.eA, F.dof > 0 ? F.chi2 / double(F.dof) : NAN, used.x.size(), F.note.empty() ? "" : "  ",
                    F.note.c_str());
      if (out.is_open()) {
        for (auto& k : key) out << k << ",";
        out << fmt::format("{:.8g},{:.4g},{:.8g},{:.4g},{:.8g},{:.4g},{:.6g},{},{:.4g},{},{:.6g},{}\n", F.xc, F.exc, F.g,
                           F.eg, F.A, F.eA, F.chi2, F.dof, F.dof > 0 ? F.chi2 / double(F.dof) : NAN, used.x.size(),
                           x_hi, F.note);
      }
    }
    if (out.is_open()) out.close();
    if (!a.plot.empty()) {
      namespace fs = std::filesystem;
      const std::string fits = a.out.empty() ? a.plot + ".fits.csv" : a.out;
      if (a.out.empty()) throw RunError("--plot needs --out (the plot reads the fits from it)");
      // the data rows used, filtered, as a CSV the plot can read
      const std::string data = a.plot + ".data.csv", py = a.plot + ".py";
      {
        std::ofstream d(data);
        for (std::size_t i = 0; i < t.header.size(); ++i) d << (i ? "," : "") << t.header[i];
        d << "\n";
        for (auto& r : t.rows) {
          bool keep = true;
          for (auto& [c, v] : filters) keep = keep && r[c] == v;
          const double x = num(r[cx]), y = num(r[cy]);
          if (!keep || !std::isfinite(x) || !std::isfinite(y) || x < a.xmin || x > a.xmax) continue;
          for (std::size_t i = 0; i < r.size(); ++i) d << (i ? "," : "") << r[i];
          d << "\n";
        }
      }
      std::ofstream(py) << kPlot;
      std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' '{}' '{}' '{}' '{}' '{}' '{}'", py, data, fits, a.plot,
                                    a.x, a.y, a.yerr, a.title);
      for (auto& g : a.group) cmd += " '" + g + "'";
      const int rc = std::system(cmd.c_str());
      fs::remove(py);
      fs::remove(data);
      if (rc != 0) throw RunError("the plot failed (needs /usr/bin/python3 with matplotlib)");
    }
    return bad ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modmd fit: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace modmd::app
