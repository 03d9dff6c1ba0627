// Lubachevsky-Stillinger packer: event-driven hard spheres (discs in 2D) whose radii grow
// linearly in time, in a periodic cube (square), from random points with zero radii, until a
// target packing fraction or jamming (reduced pressure above max_pressure).
//
// Algorithm (Lubachevsky & Stillinger 1990; Donev, Torquato & Stillinger 2005):
//  - radii R_i(t) = r_i G(t), G(t) = G0 + g t; r_i are the fixed relative radii (number mean 1),
//    g = growth_rate / 2 so that growth_rate = d(mean diameter)/dt at kT = m = 1;
//  - one scheduled event per particle (its earliest collision, or leaving its bounding sphere) in
//    an indexed binary heap; a collision stores the partner's collision counter at prediction
//    time and is dropped (the particle re-predicted) if the partner collided since;
//  - neighbour lists with bounding spheres (Donev, Torquato & Stillinger, J. Comput. Phys. 202,
//    737 (2005)): a particle is predicted only against the particles whose bounding spheres
//    overlap its own; leaving its sphere rebuilds its list (details at ball_radius below). The
//    skin shrinks as 1 / pressure, so near jamming the lists hold the contacts and little else;
//  - a cell grid of the sphere centres builds the lists; its cells are at least the largest
//    bounding-sphere diameter at a cap packing fraction; a grid event rebuilds it (larger cells)
//    if the radii outgrow it;
//  - collision rule for growing spheres: the normal relative velocity v_n becomes 2 s - v_n,
//    s = (r_i + r_j) g the growth speed of the contact distance, so the gap opens as fast as it
//    closed;
//  - every `window` collisions per particle all particles are synchronised, the reduced pressure
//    Z = 1 + sum(sigma_ij |dp_ij|) / (D N kT dt) is measured, velocities are rescaled to kT = 1,
//    the local time origin is reset (event times stay small, so gaps of 1e-12 stay resolvable)
//    and the calendar is rebuilt;
//  - check_static: after the jamming stop, one more window with g = 0 (elastic hard spheres);
//    its pressure is reported as static_pressure. A jammed packing keeps its pressure; under
//    fast growth (rate ~ thermal speed) Z is growth-driven and falls (docs/packing.md).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <modmd/plugin.hpp>
#include <modmd/progress.hpp>

#include "../common/radii.hpp"
#include "../common/species.hpp"
#include <numeric>
#include <string>
#include <vector>

namespace {
using namespace modmd;

constexpr double kPi = 3.14159265358979323846;

template <int D>
double ball_volume(double R) {
  if constexpr (D == 3) return 4.0 / 3.0 * kPi * R * R * R;
  else return kPi * R * R;
}

struct PackResult {
  double packing_fraction = 0, reduced_pressure = 0, seconds = 0, cpu_seconds = 0;
  double static_pressure = -1;  // reduced pressure of a window at zero growth after jamming (< 0: not measured)
  // rebuilds: one particle's neighbour list (it left its bounding sphere); relists: all lists
  std::uint64_t collisions = 0, events = 0, rebuilds = 0, relists = 0, windows = 0, regrids = 0;
  std::string stop;  // "packing_fraction", "jammed", "max_events"
};

// Relative radii (number mean 1) from the radii/fractions options: species in order, counts
// rounded so that they sum to N.
template <int D>
class Packer {
 public:
  struct Options {
    double growth_rate = 0.01, final_growth_rate = 0.01, switch_pressure = 1e300;
    double phi_target = 1.0, max_pressure = 1e12, window = 10.0;
    double skin = 0.05;  // room the cell grid leaves for the skin of the bounding spheres (units of n^(-1/D))
    std::uint64_t max_events = 0;
    bool check_static = false;  // after jamming: one window at zero growth, its pressure reported
    bool debug = false;
  };
  Packer(std::size_t n, const std::vector<double>& rel, const Options& o, Rng& rng) : n_(n), o_(o) {
    g_ = 0.5 * o.growth_rate;
    L_ = std::pow(static_cast<double>(n), 1.0 / D);  // number density 1 inside the packer
    p_.resize(n);
    double vol_rel = 0;
    rmax_ = 0;
    for (std::size_t i = 0; i < n; ++i) {
      p_[i].r = rel[i];
      vol_rel += ball_volume<D>(rel[i]);
      rmax_ = std::max(rmax_, rel[i]);
    }
    vol_rel_ = vol_rel;
    Vbox_ = std::pow(L_, D);
    Gtarget_ = std::pow(o.phi_target * Vbox_ / vol_rel, 1.0 / D);
    count_.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < D; ++k) p_[i].x[k] = rng.uniform() * L_;
      p_[i].t = 0;
    }
    Vec<D> mom{};
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) {
        p_[i].v[k] = rng.normal();
        mom[k] += p_[i].v[k];
      }
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k) p_[i].v[k] -= mom[k] / static_cast<double>(n);
    rescale_velocities();
    ev_kind_.assign(n, 0);
    ev_count_.assign(n, 0);
    heap_.resize(n);
    hpos_.resize(n);
    centre_.resize(n);
    rho_.resize(n);
    cell_.resize(n);
    slot_.resize(n);
    nbn_.assign(n, 0);
    for (int c = 0; c < kCodes; ++c) {  // image shifts: digit (s_k + 1) of axis k in base 3
      int rest = c;
      for (int k = 0; k < D; ++k) {
        shift_[c][k] = static_cast<double>(rest % 3 - 1) * L_;
        rest /= 3;
      }
    }
    const double cap = std::min(o.phi_target, D == 3 ? 0.76 : 0.92);
    regrid(cap);
  }

  PackResult run() {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    PackResult res;
    double Z = 1, Zjam = 0;
    bool static_window = false;
    ProgressLine progress(progress_shown());
    for (;;) {
      // one window: events until window * N collisions, the target, or the grid limit
      // Shrink the skin with the pressure: the cages (gaps ~ d / Z) and the distance a particle
      // travels in a window (~ 3 d / Z) shrink as 1 / Z, so a skin of 100 d / (Z - 1) is
      // almost never left; shorter lists (contacts and near contacts only) make the predictions
      // near jamming cheaper. All lists are rebuilt when the wanted skin has halved.
      if (Z > 2) {
        const double want = std::max(kSkinPressure * 2.0 * G0_ / (Z - 1.0), 1e-9);
        if (want < 0.5 * skin_now_) {
          skin_now_ = want;
          relist();
          ++res.relists;
          rebuilds_since_ = 0;
          coll_mark_ = res.collisions;
        }
      }
      predict_all();
      const double t_stop = (Gtarget_ - G0_) / g_;
      const double t_grid = g_ > 0 ? (Ggrid_ - G0_) / g_ : std::numeric_limits<double>::infinity();
      const std::uint64_t coll0 = res.collisions;
      const auto want = static_cast<std::uint64_t>(o_.window * static_cast<double>(n_));
      virial_ = 0;
      double tend = 0;
      bool hit_target = false, hit_grid = false;
      for (;;) {
        const std::uint32_t i = heap_[0].i;
        const double te = heap_[0].t;
        if (te >= t_stop) {
          tend = t_stop;
          hit_target = true;
          break;
        }
        if (te >= t_grid) {
          tend = t_grid;
          hit_grid = true;
          break;
        }
        tnow_ = te;
        ++res.events;
        const std::int64_t kind = ev_kind_[i];
        if (kind >= 0) {
          const auto j = static_cast<std::uint32_t>(kind);
          if (count_[j] == ev_count_[i]) {
            collide(i, j);
            ++res.collisions;
            predict(i);
            predict(j);
          } else {
            predict(i);  // stale: the partner collided since the prediction
          }
        } else {  // i reached the surface of its bounding sphere
          rebuild(i);
          ++res.rebuilds;
          predict(i);
          // The skin has become too small for the present motion (the pressure fell, e.g. in
          // the check_static window after fast growth) when rebuilds outnumber collisions:
          // double it for the following rebuilds.
          if (++rebuilds_since_ > n_ / 4 + (res.collisions - coll_mark_)) {
            skin_now_ *= 2;
            rebuilds_since_ = 0;
            coll_mark_ = res.collisions;
          }
        }
        if (res.collisions - coll0 >= want || res.events >= o_.max_events) {
          tend = tnow_;
          break;
        }
      }
      // synchronise at tend, measure, rescale, reset the local time
      double K = 0;
      for (std::size_t i = 0; i < n_; ++i) {
        advance(p_[i], tend);
        K += 0.5 * dot<D>(p_[i].v, p_[i].v);
      }
      const double kT_end = 2.0 * K / (D * static_cast<double>(n_));
      const double kT = 0.5 * (1.0 + kT_end);
      if (tend > 0) Z = 1.0 + virial_ / (D * static_cast<double>(n_) * kT * tend);
      G0_ += g_ * tend;
      for (auto& q : p_) q.t = 0;
      tnow_ = 0;
      rescale_velocities();
      ++res.windows;
      if (o_.debug)
        std::fprintf(stderr,
                     "ls: window %llu phi %.8f Z %.4g collisions %llu events %llu rebuilds %llu growth %.3g skin %.3g relists %llu neighbours %.2f\n",
                     static_cast<unsigned long long>(res.windows), packing_fraction(), Z,
                     static_cast<unsigned long long>(res.collisions), static_cast<unsigned long long>(res.events),
                     static_cast<unsigned long long>(res.rebuilds), 2 * g_, skin_now_,
                     static_cast<unsigned long long>(res.relists),
                     static_cast<double>(std::accumulate(nbn_.begin(), nbn_.end(), std::uint64_t{0})) /
                         static_cast<double>(n_));
      if (static_window) {  // the zero-growth window after jamming
        res.static_pressure = Z;
        Z = Zjam;
        res.stop = "jammed";
        break;
      }
      if (hit_target) {
        G0_ = Gtarget_;
        res.stop = "packing_fraction";
        break;
      }
      if (res.collisions - coll0 >= want && Z > o_.max_pressure) {
        if (o_.check_static) {  // one more window with the radii fixed (elastic hard spheres)
          static_window = true;
          Zjam = Z;
          g_ = 0;
          continue;
        }
        res.stop = "jammed";
        break;
      }
      if (res.events >= o_.max_events) {
        res.stop = "max_events";
        break;
      }
      if (Z > o_.switch_pressure) g_ = 0.5 * o_.final_growth_rate;
      if (hit_grid) {
        regrid(std::min(1.0, packing_fraction() + 0.05));
        ++res.regrids;
      }
      if (progress.due()) show_progress(progress, res, Z);
    }
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    res.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    res.reduced_pressure = Z;
    res.packing_fraction = packing_fraction();
    return res;
  }

  double packing_fraction() const { return std::pow(G0_, D) * vol_rel_ / Vbox_; }
  // The packing fraction towards its target (the ETA, when there is one) or the pressure towards
  // jamming.
  void show_progress(ProgressLine& line, const PackResult& res, double Z) const {
    const bool target = o_.phi_target < 1;
    line.show(fmt::format("lubachevsky-stillinger: packing fraction {:.4f}{}, reduced pressure {:.4g}, {} events",
                          packing_fraction(), target ? fmt::format(" of {:.4f}", o_.phi_target) : "", Z, res.events),
              target ? packing_fraction() / o_.phi_target : -1);
  }
  double box_length() const { return L_; }
  double radius(std::size_t i) const { return p_[i].r * G0_; }
  Vec<D> position(std::size_t i) const {  // wrapped into [0, L)
    Vec<D> q = p_[i].x;
    for (int k = 0; k < D; ++k) {
      q[k] -= L_ * std::floor(q[k] / L_);
      if (q[k] >= L_) q[k] -= L_;
    }
    return q;
  }

 private:
  static constexpr int kCodes = D == 3 ? 27 : 9;  // periodic image shifts (-1, 0, 1 per axis)
  static constexpr std::int64_t kExit = -1;       // event kind: leaves its bounding sphere
  static constexpr double kSkinPressure = 100;    // skin <= kSkinPressure mean diameters / (Z - 1)

  struct State {
    Vec<D> x;
    double t;  // local time at which x is valid
    Vec<D> v;
    double r;  // relative radius
  };

  double G(double t) const { return G0_ + g_ * t; }
  static void advance(State& q, double t) {
    const double dt = t - q.t;
    for (int k = 0; k < D; ++k) q.x[k] += q.v[k] * dt;
    q.t = t;
  }
  void rescale_velocities() {
    double K = 0;
    for (auto& q : p_) K += 0.5 * dot<D>(q.v, q.v);
    const double f = std::sqrt(0.5 * D * static_cast<double>(n_) / K);
    for (auto& q : p_)
      for (int k = 0; k < D; ++k) q.v[k] *= f;
  }

  // ---- bounding spheres and neighbour lists (Donev, Torquato & Stillinger 2005) ----
  // Particle i owns a bounding sphere: centre c_i (its position when its list was built) and
  // radius rho_i = R_i(t_b) + skin. The skin is the room the cell grid leaves, w/2 - R_max(t_b)
  // (at least the option `skin` until the grid event; large while the radii are small, so
  // dilute particles rebuild rarely), but at most skin_now_ = 100 mean diameters / (Z - 1) once
  // the pressure Z is high (run()). While i's sphere stays inside (|x_i - c_i| + R_i(t) <= rho_i;
  // leaving it is an event that rebuilds i's list) it can only touch particles whose bounding
  // spheres overlap its own: i's neighbours are the j with |c_i - c_j| < rho_i + rho_j.
  // The lists are symmetric (a rebuild removes i from its old partners' lists and adds it to
  // the new ones) and store the periodic image of j next to c_i as a shift code. The cell grid
  // holds the centres (they only change at rebuilds): cells at least 2 max(rho) wide, so a
  // rebuild finds all partners in the 3^D cells around c_i. Near jamming the particles rattle
  // in cages much smaller than the skin and rebuild almost never, and a prediction looks at
  // 5.2 partners (3D, N = 4000, Z = 1e12; 11 at Z ~ 300) instead of the ~40 particles of the
  // 27 cells around it.
  double ball_radius(std::size_t i, double Gn) const {
    return p_[i].r * Gn + std::min(skin_now_, 0.5 * wmin_ - rmax_ * Gn);
  }

  // (Re)build the grid, all bounding spheres and all lists; all particles are synchronised.
  void regrid(double phi_cap) {
    const double Gcap = std::pow(phi_cap * Vbox_ / vol_rel_, 1.0 / D);
    const double need = 2.0 * (rmax_ * Gcap + o_.skin) * (1.0 + 1e-9);
    int nc = static_cast<int>(std::floor(L_ / need));
    // dilute targets: no more than about 4 cells per particle (wider cells stay valid)
    nc = std::min(nc, std::max(3, static_cast<int>(std::floor(std::pow(4.0 * static_cast<double>(n_), 1.0 / D)))));
    double skin = o_.skin;
    if (nc < 3) {
      // small systems: three cells per axis as long as the current radii allow it, with half
      // the room left as the skin (the next grid event comes when the radii have used the rest)
      if (2.0 * rmax_ * G0_ * (1 + 1e-6) >= L_ / 3.0)
        throw RunError(fmt::format("lubachevsky-stillinger: {} particles are too few for the cell grid "
                                   "(the largest diameter exceeds a third of the box); use more particles",
                                   n_));
      nc = 3;
      skin = std::min(skin, 0.5 * (L_ / 6.0 - rmax_ * G0_));
    }
    ncell_ = 1;
    for (int k = 0; k < D; ++k) {
      nc_[k] = nc;
      w_[k] = L_ / nc;
      ncell_ *= static_cast<std::size_t>(nc);
    }
    wmin_ = w_[0];
    Ggrid_ = (0.5 * wmin_ - skin) / rmax_;  // beyond this the smallest skin would fall below `skin`
    relist();
  }
  // All bounding spheres and lists anew (all particles synchronised).
  void relist() {
    for (std::size_t i = 0; i < n_; ++i) {
      wrap(p_[i].x);  // all particles are synchronised when regrid runs
      centre_[i] = p_[i].x;
      rho_[i] = ball_radius(i, G0_);
      cell_[i] = cell_of(centre_[i]);
    }
    layout(D == 3 ? 8 : 6);
    std::fill(nbn_.begin(), nbn_.end(), 0u);
    if (nbcap_ == 0) nbcap_ = D == 3 ? 32 : 16;
    nb_.assign(n_ * nbcap_, 0);
    nbcode_.assign(n_ * nbcap_, 0);
    for (std::size_t i = 0; i < n_; ++i)
      scan_cells(static_cast<std::uint32_t>(i), [&](std::uint32_t j, int code) {
        if (j > i) add_pair(static_cast<std::uint32_t>(i), j, code);
      });
  }
  void wrap(Vec<D>& x) const {
    for (int k = 0; k < D; ++k) {
      x[k] -= L_ * std::floor(x[k] / L_);
      if (x[k] >= L_) x[k] -= L_;
    }
  }
  IVec<D> cell_of(const Vec<D>& c) const {
    IVec<D> q;
    for (int k = 0; k < D; ++k) q[k] = std::clamp(static_cast<int>(c[k] / w_[k]), 0, nc_[k] - 1);
    return q;
  }
  // Calls f(j, code) for every particle j != i whose bounding sphere overlaps i's (centres in
  // the 3^D cells around c_i); code = image shift of j next to c_i.
  template <class F>
  void scan_cells(std::uint32_t i, F&& f) const {
    const Vec<D>& ci = centre_[i];
    const double ri = rho_[i];
    std::array<std::array<std::size_t, 3>, D> nb;  // neighbour cell coordinates (times strides)
    std::array<std::array<int, 3>, D> digit;       // and their periodic shifts (+1: 0, -L, 0, +L)
    std::size_t stride = 1;
    for (int k = 0; k < D; ++k) {
      for (int o = 0; o < 3; ++o) {
        int c = cell_[i][k] + o - 1, s = 1;
        if (c < 0) {
          c += nc_[k];
          s = 0;
        } else if (c >= nc_[k]) {
          c -= nc_[k];
          s = 2;
        }
        nb[k][o] = static_cast<std::size_t>(c) * stride;
        digit[k][o] = s;
      }
      stride *= static_cast<std::size_t>(nc_[k]);
    }
    auto one = [&](std::size_t c, int code) {
      const std::uint32_t* m = members_.data() + c * cap_;
      const Vec<D>& sh = shift_[code];
      for (std::uint32_t q = 0; q < cnt_[c]; ++q) {
        const std::uint32_t j = m[q];
        if (j == i) continue;
        double d2 = 0;
        for (int k = 0; k < D; ++k) {
          const double d = centre_[j][k] + sh[k] - ci[k];
          d2 += d * d;
        }
        const double s = ri + rho_[j];
        if (d2 < s * s) f(j, code);
      }
    };
    if constexpr (D == 3) {
      for (int c = 0; c < 3; ++c)
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a)
            one(nb[2][c] + nb[1][b] + nb[0][a], digit[0][a] + 3 * digit[1][b] + 9 * digit[2][c]);
    } else {
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) one(nb[1][b] + nb[0][a], digit[0][a] + 3 * digit[1][b]);
    }
  }
  void add_pair(std::uint32_t i, std::uint32_t j, int code) {  // j's image at shift code is near i
    if (nbn_[i] == nbcap_ || nbn_[j] == nbcap_) grow_lists();
    nb_[i * nbcap_ + nbn_[i]] = j;
    nbcode_[i * nbcap_ + nbn_[i]++] = static_cast<std::uint8_t>(code);
    nb_[j * nbcap_ + nbn_[j]] = i;
    nbcode_[j * nbcap_ + nbn_[j]++] = static_cast<std::uint8_t>(kCodes - 1 - code);  // opposite shift
  }
  void grow_lists() {
    const std::size_t cap = 2 * nbcap_;
    std::vector<std::uint32_t> nb(n_ * cap);
    std::vector<std::uint8_t> code(n_ * cap);
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t q = 0; q < nbn_[i]; ++q) {
        nb[i * cap + q] = nb_[i * nbcap_ + q];
        code[i * cap + q] = nbcode_[i * nbcap_ + q];
      }
    nb_.swap(nb);
    nbcode_.swap(code);
    nbcap_ = cap;
  }
  // i left its bounding sphere: new sphere around its present position, new partners.
  void rebuild(std::uint32_t i) {
    advance(p_[i], tnow_);
    for (std::size_t q = 0; q < nbn_[i]; ++q) {  // leave the old partners' lists
      const std::uint32_t j = nb_[i * nbcap_ + q];
      std::uint32_t* l = nb_.data() + j * nbcap_;
      std::uint8_t* lc = nbcode_.data() + j * nbcap_;
      const std::uint32_t last = --nbn_[j];
      std::uint32_t s = 0;
      while (l[s] != i) ++s;
      l[s] = l[last];
      lc[s] = lc[last];
    }
    nbn_[i] = 0;
    cell_remove(i);
    wrap(p_[i].x);
    centre_[i] = p_[i].x;
    rho_[i] = ball_radius(i, G(tnow_));
    cell_[i] = cell_of(centre_[i]);
    cell_insert(i);
    scan_cells(i, [&](std::uint32_t j, int code) { add_pair(i, j, code); });
  }

  // ---- cells of the centres: fixed-capacity slots per cell ----
  void layout(std::size_t cap) {  // (re)fills the slots from cell_; grows cap until all fit
    for (;;) {
      cap_ = cap;
      members_.assign(ncell_ * cap_, 0);
      cnt_.assign(ncell_, 0);
      bool ok = true;
      for (std::size_t i = 0; i < n_ && ok; ++i) {
        const std::size_t c = flat(cell_[i]);
        if (cnt_[c] == cap_) ok = false;
        else {
          slot_[i] = cnt_[c];
          members_[c * cap_ + cnt_[c]++] = static_cast<std::uint32_t>(i);
        }
      }
      if (ok) return;
      cap *= 2;
    }
  }
  std::size_t flat(const IVec<D>& c) const {
    std::size_t f = 0;
    for (int k = D - 1; k >= 0; --k) f = f * static_cast<std::size_t>(nc_[k]) + static_cast<std::size_t>(c[k]);
    return f;
  }
  void cell_remove(std::uint32_t i) {  // swap with the last member
    const std::size_t c = flat(cell_[i]);
    const std::uint32_t last = members_[c * cap_ + --cnt_[c]];
    members_[c * cap_ + slot_[i]] = last;
    slot_[last] = slot_[i];
  }
  void cell_insert(std::uint32_t i) {
    const std::size_t c = flat(cell_[i]);
    if (cnt_[c] == cap_) {
      layout(2 * cap_);  // i is already in cell_[i]
      return;
    }
    slot_[i] = cnt_[c];
    members_[c * cap_ + cnt_[c]++] = i;
  }

  // ---- collisions ----
  void collide(std::uint32_t i, std::uint32_t j) {
    State& a = p_[i];
    State& b = p_[j];
    advance(a, tnow_);
    advance(b, tnow_);
    Vec<D> d;
    double r2 = 0;
    for (int k = 0; k < D; ++k) {
      d[k] = b.x[k] - a.x[k];
      d[k] -= L_ * std::round(d[k] / L_);
      r2 += d[k] * d[k];
    }
    const double r = std::sqrt(r2);
    double vn = 0;
    for (int k = 0; k < D; ++k) {
      d[k] /= r;
      vn += (b.v[k] - a.v[k]) * d[k];
    }
    const double sum = a.r + b.r;
    const double s = sum * g_;
    const double delta = 2.0 * (s - vn);  // v_n -> 2 s - v_n
    ++count_[i];
    ++count_[j];
    if (delta <= 0) return;  // already separating faster than the growth (roundoff case)
    const double h = 0.5 * delta;  // equal unit masses: each gets half
    for (int k = 0; k < D; ++k) {
      a.v[k] -= h * d[k];
      b.v[k] += h * d[k];
    }
    virial_ += sum * G(tnow_) * h;  // sigma_ij * |dp|, |dp| = mu * delta = delta / 2
  }

  // The earliest event of i from now on: a collision with a partner in its neighbour list, or
  // reaching the surface of its bounding sphere.
  void predict(std::uint32_t i) {
    State& me = p_[i];
    advance(me, tnow_);
    const Vec<D> xi = me.x, vi = me.v;
    const double ri = me.r;
    const double Gn = G(tnow_), g = g_;
    const double tn = tnow_;
    // exit: |u + v t| = a - s t with u = x_i - c_i, a = rho_i - R_i, s = r_i g (the sphere grows
    // inside a fixed ball). f(t) = A t^2 + 2 B t + C, C < 0 inside; the first root is
    // -C / (B + sqrt(B^2 - A C)) for either sign of A (no cancellation).
    double best;
    {
      const double a = rho_[i] - ri * Gn, s = ri * g;
      double A = -s * s, B = a * s, C = -a * a;
      for (int k = 0; k < D; ++k) {
        const double u = xi[k] - centre_[i][k];
        A += vi[k] * vi[k];
        B += u * vi[k];
        C += u * u;
      }
      const double den = B + std::sqrt(std::max(B * B - A * C, 0.0));
      best = C >= 0 ? 0.0 : den > 0 ? -C / den : std::numeric_limits<double>::infinity();
    }
    std::int64_t kind = kExit;
    std::uint32_t partner = 0;
    bool coll = false;
    const State* P = p_.data();
    const std::uint32_t* nb = nb_.data() + i * nbcap_;
    const std::uint8_t* code = nbcode_.data() + i * nbcap_;
    const std::uint32_t cnt = nbn_[i];
    for (std::uint32_t q = 0; q < cnt; ++q) {
      const std::uint32_t j = nb[q];
      const State& o = P[j];
      const Vec<D>& sh = shift_[code[q]];
      const double dtj = tn - o.t;
      double C = 0, b0 = 0, A0 = 0;
      for (int k = 0; k < D; ++k) {
        const double dx = o.x[k] + o.v[k] * dtj + (sh[k] - xi[k]);
        const double dv = o.v[k] - vi[k];
        C += dx * dx;
        b0 += dx * dv;
        A0 += dv * dv;
      }
      const double sum = ri + o.r;
      const double sig = sum * Gn, s = sum * g;
      const double b = b0 - sig * s;
      const double A = A0 - s * s;
      if (b >= 0 && A >= 0) continue;
      C -= sig * sig;
      double tc;
      if (C <= 0) {
        if (b >= 0) continue;
        tc = 0;  // touching (roundoff overlap) and approaching
      } else {
        const double disc = b * b - A * C;
        if (disc < 0) continue;
        tc = C / (-b + std::sqrt(disc));
      }
      if (tc < best) {
        best = tc;
        partner = j;
        coll = true;
      }
    }
    if (coll) {
      kind = partner;
      ev_count_[i] = count_[partner];
    }
    ev_kind_[i] = kind;
    // the event time lives in i's heap entry (entry i itself while predict_all fills the heap)
    const double tnew = tn + best;
    const std::uint32_t k = hpos_[i];
    const double told = heap_[k].t;
    heap_[k].t = tnew;
    if (in_heap_) {
      if (tnew < told) sift_up(k);
      else sift_down(k);
    }
  }

  void predict_all() {
    in_heap_ = false;
    for (std::size_t i = 0; i < n_; ++i) {
      heap_[i] = {0.0, static_cast<std::uint32_t>(i)};
      hpos_[i] = static_cast<std::uint32_t>(i);
    }
    for (std::size_t i = 0; i < n_; ++i) predict(static_cast<std::uint32_t>(i));
    for (std::size_t k = n_ / 2 + 1; k-- > 0;) sift_down(k);
    in_heap_ = true;
  }

  // ---- indexed binary min-heap of (event time, particle); the times are stored in the heap
  // itself so that sifting reads contiguous memory ----
  void sift_up(std::size_t k) {
    const HeapEntry e = heap_[k];
    while (k > 0) {
      const std::size_t par = (k - 1) / 2;
      if (heap_[par].t <= e.t) break;
      heap_[k] = heap_[par];
      hpos_[heap_[k].i] = static_cast<std::uint32_t>(k);
      k = par;
    }
    heap_[k] = e;
    hpos_[e.i] = static_cast<std::uint32_t>(k);
  }
  void sift_down(std::size_t k) {
    if (k >= n_) return;
    const HeapEntry e = heap_[k];
    for (;;) {
      std::size_t c = 2 * k + 1;
      if (c >= n_) break;
      if (c + 1 < n_ && heap_[c + 1].t < heap_[c].t) ++c;
      if (heap_[c].t >= e.t) break;
      heap_[k] = heap_[c];
      hpos_[heap_[k].i] = static_cast<std::uint32_t>(k);
      k = c;
    }
    heap_[k] = e;
    hpos_[e.i] = static_cast<std::uint32_t>(k);
  }

  std::size_t n_;
  Options o_;
  double g_ = 0;
  double L_ = 0, Vbox_ = 0, vol_rel_ = 0, rmax_ = 0, Gtarget_ = 0;
  double G0_ = 0, tnow_ = 0, virial_ = 0;
  std::vector<State> p_;
  std::vector<std::uint64_t> count_;
  // events: kind >= 0: collision with that particle; kExit: leaves its bounding sphere; the
  // time of i's event is heap_[hpos_[i]].t
  std::vector<std::int64_t> ev_kind_;
  std::vector<std::uint64_t> ev_count_;
  struct HeapEntry {
    double t;
    std::uint32_t i;
  };
  std::vector<HeapEntry> heap_;
  std::vector<std::uint32_t> hpos_;
  bool in_heap_ = false;
  // bounding spheres and neighbour lists (nbcap_ slots per particle)
  std::vector<Vec<D>> centre_;
  std::vector<double> rho_;
  std::array<Vec<D>, kCodes> shift_{};
  std::size_t nbcap_ = 0;
  double skin_now_ = std::numeric_limits<double>::infinity();  // skin of new bounding spheres
  std::uint64_t rebuilds_since_ = 0, coll_mark_ = 0;            // since the last skin change
  std::vector<std::uint32_t> nb_, nbn_;
  std::vector<std::uint8_t> nbcode_;
  // cells of the centres
  std::array<int, D> nc_{};
  Vec<D> w_{};
  double wmin_ = 0, Ggrid_ = 0;
  std::size_t ncell_ = 0, cap_ = 8;
  std::vector<std::uint32_t> members_, cnt_, slot_;
  std::vector<IVec<D>> cell_;
};

template <int D>
class LubachevskyStillinger final : public Initializer<D> {
 public:
  explicit LubachevskyStillinger(const Params& p)
      : count_(static_cast<std::size_t>(p.integer("count"))),
        growth_(p.number("growth_rate")),
        final_growth_(p.has("final_growth_rate") ? p.number("final_growth_rate") : p.number("growth_rate")),
        switch_(p.number("switch_pressure")),
        Zmax_(p.number("max_pressure")),
        mean_radius_(p.number("mean_radius")),
        mass_(p.number("mass")),
        max_events_(static_cast<std::uint64_t>(p.integer("max_events"))),
        window_(p.number("window")),
        skin_(p.number("skin")),
        species_(packing::Species::from(p)),
        dist_(packing::RadiusDistribution::from(p, 1.0)),
        volume_masses_(p.string("masses") == "volume"),
        quiet_(p.boolean("quiet")),
        check_static_(p.boolean("check_static")) {
    if (packing::RadiusDistribution::given(p) && (species_.radii != std::vector<double>{1.0} || p.has("fractions")))
      throw ParamError("distribution", "give either 'radii'/'fractions' (species) or 'distribution', not both");
    use_dist_ = packing::RadiusDistribution::given(p);
    if (p.has("packing_fraction")) phi_ = p.number("packing_fraction");
    if (p.has("seed")) seed_ = p.integer("seed"), has_seed_ = true;
    if (p.has("report")) report_ = p.string("report");
  }
  Requirements requirements() const override {
    Requirements r;
    r.provides = {fields::radius};
    return r;
  }
  void apply(InitContext<D>& ctx) override {
    if (ctx.particles.size() != 0)
      throw RunError("lubachevsky-stillinger creates the particles: put it before other initializers that add any");
    Rng own(static_cast<std::uint64_t>(seed_));
    Rng& rng = has_seed_ ? own : ctx.rng;
    typename Packer<D>::Options o;
    o.growth_rate = growth_;
    o.final_growth_rate = final_growth_;
    o.switch_pressure = switch_;
    o.phi_target = phi_;
    o.max_pressure = Zmax_;
    o.window = window_;
    o.skin = skin_;
    o.max_events = max_events_;
    o.check_static = check_static_;
    o.debug = std::getenv("MODMD_LS_DEBUG") != nullptr;
    std::vector<double> rel;
    if (use_dist_) {  // drawn from the same stream, before the positions
      rel = dist_.draw(count_, rng);
      packing::RadiusDistribution::normalize(rel, 1.0);
    } else {
      rel = species_.particle_radii(count_, 1.0);
    }
    Packer<D> pk(count_, rel, o, rng);
    const PackResult res = pk.run();
    // scale lengths so that the number-mean radius is mean_radius
    double mean = 0;
    for (std::size_t i = 0; i < count_; ++i) mean += pk.radius(i);
    mean /= static_cast<double>(count_);
    const double lam = mean_radius_ / mean;
    Vec<D> L;
    std::array<bool, D> per;
    for (int k = 0; k < D; ++k) {
      L[k] = pk.box_length() * lam;
      per[k] = true;
    }
    ctx.box.set(L, per);
    ctx.box_set = true;
    auto& P = ctx.particles;
    for (std::size_t i = 0; i < count_; ++i) {
      Vec<D> x = pk.position(i);
      for (int k = 0; k < D; ++k) x[k] = std::min(x[k] * lam, std::nextafter(L[k], 0.0));
      P.add(x, Vec<D>{}, 1.0 / mass_);  // velocities 0: later initializers decide
    }
    auto& rad = P.field(fields::radius);
    for (std::size_t i = 0; i < count_; ++i) rad[i] = pk.radius(i) * lam;
    if (volume_masses_) {
      const packing::MassRule rule{true, mass_, mean_radius_};
      for (std::size_t i = 0; i < count_; ++i) P.inv_mass[i] = 1.0 / rule.template mass<D>(rad[i]);
    }
    const double eps = res.seconds > 0 ? static_cast<double>(res.events) / res.seconds : 0.0;
    const std::string line = fmt::format(
        "lubachevsky-stillinger: N = {}, D = {}, packing fraction {:.6f}, reduced pressure {:.4g}{}, stop: {}, "
        "{} collisions, {} events ({} neighbour-list rebuilds), {:.3f} s ({:.3f} s CPU), {:.3g} events/s, {:.3g} collisions/s",
        count_, D, res.packing_fraction, res.reduced_pressure,
        res.static_pressure >= 0 ? fmt::format(" (static {:.4g})", res.static_pressure) : std::string(), res.stop,
        res.collisions, res.events, res.rebuilds, res.seconds, res.cpu_seconds, eps, res.seconds > 0 ? static_cast<double>(res.collisions) / res.seconds : 0.0);
    if (!quiet_) std::printf("%s\n", line.c_str());
    if (!report_.empty()) {
      std::ofstream f(report_);
      if (!f) throw RunError("lubachevsky-stillinger: cannot write the report file '" + report_ + "'");
      f << fmt::format(
          "{{\"count\": {}, \"dimension\": {}, \"packing_fraction\": {:.12g}, \"reduced_pressure\": {:.6g}, "
          "\"stop\": \"{}\", \"collisions\": {}, \"events\": {}, \"cell_crossings\": 0, \"list_rebuilds\": {}, \"relists\": {}, \"windows\": {}, "
          "\"regrids\": {}, \"seconds\": {:.6g}, \"cpu_seconds\": {:.6g}, \"events_per_second\": {:.6g}, "
          "\"growth_rate\": {}, \"static_pressure\": {:.6g}, "
          "\"box_length\": {:.12g}}}\n",
          count_, D, res.packing_fraction, res.reduced_pressure, res.stop, res.collisions, res.events,
          res.rebuilds, res.relists, res.windows, res.regrids, res.seconds, res.cpu_seconds, eps, growth_,
          res.static_pressure, L[0]);
    }
  }

 private:
  std::size_t count_;
  double growth_, final_growth_, switch_, Zmax_, mean_radius_, mass_;
  std::uint64_t max_events_;
  double window_, skin_;
  packing::Species species_;
  packing::RadiusDistribution dist_;
  bool volume_masses_;
  bool use_dist_ = false;
  bool quiet_;
  bool check_static_;
  double phi_ = 1.0;
  std::int64_t seed_ = 0;
  bool has_seed_ = false;
  std::string report_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "lubachevsky-stillinger", modmd::Kind::Initializer, "1.0",
    "event-driven hard-sphere/disc packing with linearly growing radii (LS); sets a periodic cube and the radii",
    modmd::packing::with_distribution_params({modmd::param_int("count", std::nullopt, "number of particles", 1, 100'000'000),
     modmd::optional_param(modmd::param_float(
         "packing_fraction", std::nullopt, "",
         "stop when this packing fraction is reached (absent: grow until jammed, reduced pressure > max_pressure)", 0.0,
         1.0)),
     modmd::positive(modmd::param_float("growth_rate", 0.03, "",
                                        "d(mean diameter)/dt in units of the thermal speed sqrt(kT/m) (kT = m = 1)")),
     modmd::optional_param(modmd::positive(modmd::param_float(
         "final_growth_rate", std::nullopt, "",
         "growth rate once the reduced pressure exceeds switch_pressure (absent: growth_rate throughout)"))),
     modmd::positive(modmd::param_float("switch_pressure", 1e3, "",
                                        "reduced pressure above which final_growth_rate applies")),
     modmd::positive(modmd::param_float("max_pressure", 1e12, "",
                                        "jammed when the reduced pressure PV/(NkT) of a window exceeds this")),
     modmd::param_floats("radii", std::vector<double>{1.0}, "",
                         "relative radii of the species (ratios are kept; rescaled to mean_radius)"),
     modmd::optional_param(modmd::param_floats("fractions", std::nullopt, "",
                                               "number fraction of each species (default: equal)")),
     modmd::positive(modmd::param_float("mean_radius", 1.0, "length",
                                        "number-mean radius of the final packing (sets the length scale and box)")),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass of the created particles")),
     modmd::param_string("masses", "unit", "unit: every particle has `mass`; volume: mass * (R / mean_radius)^D",
                         {"unit", "volume"}),
     modmd::param_int("max_events", 4'000'000'000, "stop (with a warning in the summary) after this many events", 1),
     modmd::positive(modmd::param_float("window", 10.0, "",
                                        "collisions per particle between synchronisations (pressure, rescaling)")),
     modmd::positive(modmd::param_float(
         "skin", 0.05, "",
         "room the cell grid leaves for the skin of the neighbour-list bounding spheres, in units of the mean "
         "interparticle distance n^(-1/D) (about one diameter at jamming); at high pressure the skin shrinks "
         "below it (as 100 mean diameters / (Z - 1)); only the speed depends on it")),
     modmd::optional_param(modmd::param_int("seed", std::nullopt,
                                            "own seed instead of the scene's stream for this initializer", 0)),
     modmd::optional_param(modmd::param_string("report", std::nullopt,
                                               "write the summary as one JSON object to this file")),
     modmd::param_bool("quiet", false, "do not print the one-line summary on stdout"),
     modmd::param_bool("check_static", false,
                       "after jamming run one more window with the radii fixed and report its reduced pressure "
                       "(static_pressure): a jammed packing keeps it, a packing that only looked jammed under "
                       "fast growth loses it")}, false),
    modmd::factory2<LubachevskyStillinger>(), modmd::factory3<LubachevskyStillinger>()})
