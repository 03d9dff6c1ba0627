// The pair layer (modmd/pair.hpp) driven directly, with evaluators written here, on hand-made
// neighbour lists in the plain and the compact form. This file is compiled once per x86-64
// instruction-set level (tests/pair/CMakeLists.txt), so each SIMD width is checked. References:
// all-pairs sums in long double with the exact minimum image, written out here from the formulas.
//  - per-species coefficients (a Lennard-Jones mixture, Lorentz-Berthelot rules);
//  - extra per-particle outputs into a field, and per-particle energies, against the pair sums;
//  - a non-central force (along the relative velocity) and its virial d . F;
//  - bonded evaluators with history values: kept through accepted passes, carried by id
//    through a re-sort and a rebuild, through a checkpoint (save/load state), lost bonds booked;
//  - 1, 2 and 3 threads: bit-identical for a fixed count, equal to rounding across counts.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <modmd/pair.hpp>
#include <numeric>
#include <random>
#include <vector>

using namespace modmd;

namespace {

// ---- evaluators ---------------------------------------------------------------------------
// Lennard-Jones between species a, b with eps_ab = sqrt(eps_a eps_b), sigma_ab = (sigma_a +
// sigma_b) / 2, plus per-particle outputs: the number of interacting partners and sum of +-r2.
struct Mixture {
  static constexpr int coefficients = 2;
  static constexpr int extras = 2;
  static constexpr const char* extra_field = "test_extra";
  std::vector<double> eps{1.0, 0.5, 2.0}, sigma{1.0, 0.8, 1.2};
  double rc = 2.5;
  explicit Mixture(const Params&) {}
  double cutoff() const { return rc; }
  int species() const { return 3; }
  std::array<double, 2> coefficients_for(int a, int b) const {
    const double s = 0.5 * (sigma[a] + sigma[b]);
    return {std::sqrt(eps[a] * eps[b]), s * s};
  }
  template <class P>
  void operator()(P& p) const {
    const auto s2 = p.c[1] / p.r2, s6 = s2 * s2 * s2;
    p.force = 24.0 * p.c[0] * s6 * (2.0 * s6 - 1.0) / p.r2;
    p.energy = 4.0 * p.c[0] * s6 * (s6 - 1.0);
    p.extra_i[0] = 1.0 + 0.0 * p.r2;
    p.extra_j[0] = 1.0 + 0.0 * p.r2;
    p.extra_i[1] = p.r2;
    p.extra_j[1] = -p.r2;
  }
};

// A soft repulsion plus a drag along the relative velocity, F_i = -g (v_i - v_j) w(r): a
// non-central force (fv).
struct Drag {
  static constexpr unsigned inputs = pair::velocity;
  static constexpr bool noncentral = true;
  double rc = 1.5, k = 3.0, g = 0.7;
  explicit Drag(const Params&) {}
  double cutoff() const { return rc; }
  template <class P>
  void operator()(P& p) const {
    const auto r = pair::sqrt(p.r2), w = 1.0 - r / rc;
    p.force = k * w / r;
    p.energy = 0.5 * k * rc * w * w;
    for (std::size_t a = 0; a < p.dv.size(); ++a) p.fv[a] = -g * w * p.dv[a];
  }
};

// Bonds between pairs closer than rb that stay below rc; history: the number of accepted passes
// the bond has seen; breaking dissipates that number (so the books can be checked).
struct Counter {
  static constexpr bool bonded = true;
  static constexpr int history = 1;
  double rb = 1.0, rc = 1.6;
  explicit Counter(const Params&) {}
  double cutoff() const { return rc; }
  template <class P>
  auto bond(P& p) const {
    const auto now = pair::select_mask(p.bonded, p.r2 < rc * rc, p.r2 < rb * rb);
    p.history[0] = pair::select(p.bonded, p.history[0] + 1.0, 1.0);
    return now;
  }
  template <class P>
  auto interacts(const P& p) const {
    return p.bonded;
  }
  template <class P>
  void operator()(P& p) const {
    p.force = 0.0 * p.r2 + 0.1;  // a weak constant spring F = -0.1 r (attraction)
    p.force = -p.force;
    p.energy = 0.05 * p.r2;
  }
  template <int D>
  double event(const pair::Event<D>& e) const {
    return e.formed ? 0.0 : 1.0;
  }
};

}  // namespace

namespace {

// ---- the state and hand-made lists -------------------------------------------------------
template <int D>
struct System {
  Particles<D> P;
  Box<D> box;
  Rng rng{1};
};

template <int D>
System<D> random_system(std::size_t n, double L, unsigned seed, bool species = false) {
  System<D> s;
  Vec<D> len;
  std::array<bool, D> per;
  for (int a = 0; a < D; ++a) len[a] = L, per[a] = true;
  s.box.set(len, per);
  s.P.resize(n);
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, L), v(-1.0, 1.0);
  // a jittered lattice: no two particles much closer than the spacing
  const int m = static_cast<int>(std::ceil(std::pow(static_cast<double>(n), 1.0 / D)));
  const double a0 = L / m;
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t q = i;
    for (int a = 0; a < D; ++a) {
      s.P.x[i][a] = (static_cast<double>(q % m) + 0.5 + 0.3 * v(g)) * a0;
      q /= m;
      s.P.v[i][a] = v(g);
    }
  }
  if (species) {
    auto& sp = s.P.enable_field(pair::species_field);
    for (std::size_t i = 0; i < n; ++i) sp[i] = static_cast<double>(i % 3);
  }
  return s;
}

// The half list of all pairs closer than radius, each row's plain partners first (nearest image
// = plain difference), in a shuffled order so that the compact form needs escapes.
template <int D>
PairList make_list(const System<D>& s, double radius, bool compact, unsigned seed) {
  PairList L;
  const std::size_t n = s.P.size();
  L.radius = radius;
  L.offset.assign(n + 1, 0);
  L.image.assign(n, 0);
  std::vector<std::vector<std::uint32_t>> plain(n), across(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec<D> d = s.box.displacement_exact(s.P.x[i], s.P.x[j]);
      if (dot<D>(d, d) >= radius * radius) continue;
      bool p = true;
      for (int a = 0; a < D; ++a) p &= d[a] == s.P.x[i][a] - s.P.x[j][a];
      (p ? plain[i] : across[i]).push_back(static_cast<std::uint32_t>(j));
    }
  std::mt19937 g(seed);
  for (std::size_t i = 0; i < n; ++i) {
    std::shuffle(plain[i].begin(), plain[i].end(), g);
    std::shuffle(across[i].begin(), across[i].end(), g);
  }
  L.compact = compact;
  std::vector<std::uint16_t> w;
  for (std::size_t i = 0; i < n; ++i) {
    if (!compact) {
      L.offset[i] = static_cast<std::uint32_t>(L.j.size());
      L.j.insert(L.j.end(), plain[i].begin(), plain[i].end());
      L.image[i] = static_cast<std::uint32_t>(L.j.size());
      L.j.insert(L.j.end(), across[i].begin(), across[i].end());
      continue;
    }
    L.offset[i] = static_cast<std::uint32_t>(L.code.size());
    for (int part = 0; part < 2; ++part) {
      if (part == 1) L.image[i] = static_cast<std::uint32_t>(L.code.size());
      const auto& p = part ? across[i] : plain[i];
      w.assign(3 * p.size() + 1, 0);
      std::uint32_t base = PairList::start(i);
      const std::size_t k = PairList::encode(p.data(), p.size(), base, w.data());
      L.code.insert(L.code.end(), w.begin(), w.begin() + static_cast<std::ptrdiff_t>(k));
      L.count += p.size();
    }
  }
  L.offset[n] = static_cast<std::uint32_t>(compact ? L.code.size() : L.j.size());
  if (compact) L.code.insert(L.code.end(), 8, 0);
  L.builds = 1;
  return L;
}

template <int D, class E>
std::unique_ptr<pair::PairForce<D, E>> make_force(System<D>& s, int threads, double dt = 0.01) {
  auto f = std::make_unique<pair::PairForce<D, E>>(Params{});
  const auto req = f->requirements();
  for (const auto& name : req.provides) s.P.enable_field(name);
  f->setup(SetupContext<D>{s.P, s.box, s.rng, dt, Threads{threads, false}});
  return f;
}

template <int D, class F>
ForceResult evaluate(F& force, System<D>& s, const PairList& L, bool energy, bool per_particle, bool accepted = false) {
  for (auto& f : s.P.f) f = Vec<D>{};
  if (per_particle) {
    auto& e = s.P.enable_field(fields::energy);
    std::fill(e.begin(), e.end(), 0.0);
  }
  ForceContext<D> ctx{s.P, s.box, &L, 0.0, 0};
  ForceRequest req;
  req.energy = req.virial = energy;
  req.per_particle_energy = per_particle;
  ForceResult r;
  if (accepted) force.accept_and_compute(ctx, req, r);
  else force.compute(ctx, req, r);
  return r;
}

// Every way the loop can walk a list: the plain form by rows and by entries, the compact form.
constexpr std::array<std::pair<bool, pair::Traversal>, 3> traversals{
    {{false, pair::Traversal::rows}, {false, pair::Traversal::entries}, {true, pair::Traversal::rows}}};

double max_rel(const std::vector<std::array<long double, 3>>& ref, const auto& got, int D) {
  long double m = 0, e = 0;
  for (std::size_t i = 0; i < ref.size(); ++i)
    for (int a = 0; a < D; ++a) {
      m = std::max(m, std::fabs(ref[i][a]));
      e = std::max(e, std::fabs(ref[i][a] - got[i][a]));
    }
  return static_cast<double>(m > 0 ? e / m : 1.0);
}

}  // namespace

TEST_CASE_TEMPLATE("species coefficients, extras and per-particle energy against an all-pairs sum", T,
                   std::integral_constant<int, 2>, std::integral_constant<int, 3>) {
  constexpr int D = T::value;
  CAPTURE(pair::width);
  auto s = random_system<D>(D == 3 ? 1000 : 900, D == 3 ? 11.0 : 30.0, 7, true);
  const Mixture mix{Params{}};
  // reference
  std::vector<std::array<long double, 3>> f(s.P.size(), {0, 0, 0});
  std::vector<long double> pe(s.P.size(), 0), count(s.P.size(), 0), sr2(s.P.size(), 0);
  long double energy = 0, virial = 0;
  for (std::size_t i = 0; i < s.P.size(); ++i)
    for (std::size_t j = i + 1; j < s.P.size(); ++j) {
      const Vec<D> d = s.box.displacement_exact(s.P.x[i], s.P.x[j]);
      const long double r2 = dot<D>(d, d);
      if (r2 >= 2.5L * 2.5L) continue;
      const int a = static_cast<int>(i % 3), b = static_cast<int>(j % 3);
      const long double eps = std::sqrt(static_cast<long double>(mix.eps[a]) * mix.eps[b]);
      const long double sg = 0.5L * (static_cast<long double>(mix.sigma[a]) + mix.sigma[b]);
      const long double s6 = std::pow(sg * sg / r2, 3);
      const long double fr = 24 * eps * s6 * (2 * s6 - 1) / r2, u = 4 * eps * s6 * (s6 - 1);
      for (int k = 0; k < D; ++k) f[i][k] += fr * d[k], f[j][k] -= fr * d[k];
      energy += u;
      virial += fr * r2;
      pe[i] += u / 2, pe[j] += u / 2;
      count[i] += 1, count[j] += 1;
      sr2[i] += r2, sr2[j] -= r2;
    }
  for (auto [compact, traversal] : traversals)
    for (int threads : {1, 2, 3}) {
      CAPTURE(compact);
      const int traversal_index = static_cast<int>(traversal);
      CAPTURE(traversal_index);
      CAPTURE(threads);
      const PairList L = make_list<D>(s, 2.8, compact, 3);
      auto force = make_force<D, Mixture>(s, threads);
      force->set_traversal(traversal);
      auto& extra = s.P.field("test_extra");
      std::fill(extra.begin(), extra.end(), 0.0);
      const ForceResult r = evaluate<D>(*force, s, L, true, true);
      CHECK(force->by_entries() == (traversal == pair::Traversal::entries));
      CHECK(max_rel(f, s.P.f, D) < 1e-12);
      CHECK(r.energy == doctest::Approx(static_cast<double>(energy)).epsilon(1e-12));
      CHECK(r.virial == doctest::Approx(static_cast<double>(virial)).epsilon(1e-12));
      const auto& e = s.P.field(fields::energy);
      double pe_err = 0, sum = 0;
      for (std::size_t i = 0; i < s.P.size(); ++i) {
        pe_err = std::max(pe_err, std::fabs(e[i] - static_cast<double>(pe[i])));
        sum += e[i];
        CHECK(extra[2 * i] == static_cast<double>(count[i]));
      }
      CHECK(pe_err < 1e-12 * std::fabs(static_cast<double>(energy)));
      CHECK(sum == doctest::Approx(r.energy).epsilon(1e-12));
      long double sr_err = 0;
      for (std::size_t i = 0; i < s.P.size(); ++i) sr_err = std::max(sr_err, std::fabs(extra[2 * i + 1] - sr2[i]));
      CHECK(sr_err < 1e-11);
      // forces only: the same forces, no energy
      const auto keep = s.P.f;
      const ForceResult r0 = evaluate<D>(*force, s, L, false, false);
      CHECK(r0.energy == 0.0);
      CHECK(max_rel(f, s.P.f, D) < 1e-12);
      if (threads == 1) continue;
      // a fixed thread count is bit-reproducible
      evaluate<D>(*force, s, L, false, false);
      const auto again = s.P.f;
      evaluate<D>(*force, s, L, false, false);
      CHECK(s.P.f == again);
    }
  // a species outside the table is refused with the particle's id
  s.P.field(pair::species_field)[5] = 3.0;
  const PairList L = make_list<D>(s, 2.8, false, 3);
  auto force = make_force<D, Mixture>(s, 1);
  CHECK_THROWS_WITH_AS(evaluate<D>(*force, s, L, false, false), doctest::Contains("species 3"), std::runtime_error);
}

TEST_CASE_TEMPLATE("a non-central force (fv): forces and the virial d . F against an all-pairs sum", T,
                   std::integral_constant<int, 2>, std::integral_constant<int, 3>) {
  constexpr int D = T::value;
  auto s = random_system<D>(D == 3 ? 729 : 900, D == 3 ? 8.0 : 26.0, 11);
  const Drag e{Params{}};
  std::vector<std::array<long double, 3>> f(s.P.size(), {0, 0, 0});
  long double energy = 0, virial = 0;
  for (std::size_t i = 0; i < s.P.size(); ++i)
    for (std::size_t j = i + 1; j < s.P.size(); ++j) {
      const Vec<D> d = s.box.displacement_exact(s.P.x[i], s.P.x[j]);
      const long double r = std::sqrt(static_cast<long double>(dot<D>(d, d)));
      if (r >= e.rc) continue;
      const long double w = 1 - r / e.rc;
      for (int k = 0; k < D; ++k) {
        const long double F = e.k * w * d[k] / r - e.g * w * (static_cast<long double>(s.P.v[i][k]) - s.P.v[j][k]);
        f[i][k] += F, f[j][k] -= F;
        virial += F * d[k];
      }
      energy += 0.5L * e.k * e.rc * w * w;
    }
  for (auto [compact, traversal] : traversals)
    for (int threads : {1, 2}) {
      CAPTURE(compact);
      const int traversal_index = static_cast<int>(traversal);
      CAPTURE(traversal_index);
      CAPTURE(threads);
      const PairList L = make_list<D>(s, 1.7, compact, 5);
      auto force = make_force<D, Drag>(s, threads);
      force->set_traversal(traversal);
      const ForceResult r = evaluate<D>(*force, s, L, true, false);
      CHECK(force->by_entries() == (traversal == pair::Traversal::entries));
      CHECK(max_rel(f, s.P.f, D) < 1e-12);
      CHECK(r.energy == doctest::Approx(static_cast<double>(energy)).epsilon(1e-12));
      CHECK(r.virial == doctest::Approx(static_cast<double>(virial)).epsilon(1e-11));
    }
}

TEST_CASE("the layer walks a plain list of short rows by entries and one of long rows by rows") {
  // Short rows: about one partner per particle (a chunk of a row would have one lane in use at
  // any width); long rows: ~90, several chunks at any width. The two traversals of one list give
  // the same forces up to the order of the sums.
  constexpr int D = 3;
  auto s = random_system<D>(729, 9.0, 11);
  for (double radius : {1.0, 3.5}) {
    CAPTURE(radius);
    const PairList L = make_list<D>(s, radius, false, 5);
    const double mean = static_cast<double>(L.pairs()) / static_cast<double>(L.rows());
    CAPTURE(mean);
    REQUIRE((radius < 2 ? mean < 2 : mean > 40));
    auto force = make_force<D, Drag>(s, 1);
    evaluate<D>(*force, s, L, false, false);
    CHECK(force->by_entries() == (radius < 2));
    const auto got = s.P.f;
    force->set_traversal(radius < 2 ? pair::Traversal::rows : pair::Traversal::entries);
    evaluate<D>(*force, s, L, false, false);
    CHECK(force->by_entries() == (radius >= 2));
    double err = 0, largest = 0;
    for (std::size_t i = 0; i < s.P.size(); ++i)
      for (int a = 0; a < D; ++a) {
        err = std::max(err, std::fabs(got[i][a] - s.P.f[i][a]));
        largest = std::max(largest, std::fabs(got[i][a]));
      }
    CHECK(largest > 0);
    CHECK(err <= 1e-13 * largest);
  }
}

namespace {
// The bonds of a force, as (id, id) -> history value, from its checkpoint state.
template <int D, class F>
std::map<std::pair<std::int64_t, std::int64_t>, double> bonds_of(const F& force, const System<D>& s, const PairList& L) {
  StateArchive a;
  force.save_state(a);
  const auto& entries = a.u64("bond_entries");
  const auto& values = a.doubles("bond_values");
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // by ordinal
  for (std::size_t i = 0; i < L.rows(); ++i) L.partners(i, [&](std::uint32_t j, bool) { pairs.emplace_back(i, j); });
  std::map<std::pair<std::int64_t, std::int64_t>, double> out;
  for (std::size_t k = 0; k < entries.size(); ++k) {
    auto [i, j] = pairs[entries[k]];
    auto a_ = s.P.id[i], b_ = s.P.id[j];
    out[{std::min(a_, b_), std::max(a_, b_)}] = values[k];
  }
  return out;
}
}  // namespace

TEST_CASE("bonded evaluator with history values: accepted passes, re-sort and rebuild by id, checkpoint, lost bonds") {
  constexpr int D = 3;
  for (auto [compact, traversal] : traversals)
    for (int threads : {1, 2}) {
      CAPTURE(compact);
      const int traversal_index = static_cast<int>(traversal);
      CAPTURE(traversal_index);
      CAPTURE(threads);
      auto s = random_system<D>(3000, 14.0, 13);
      PairList L = make_list<D>(s, 1.8, compact, 9);
      auto force = make_force<D, Counter>(s, threads);
      force->set_traversal(traversal);
      // expected bonds: pairs closer than rb at the first accepted pass
      std::map<std::pair<std::int64_t, std::int64_t>, double> want;
      for (std::size_t i = 0; i < s.P.size(); ++i)
        L.partners(i, [&](std::uint32_t j, bool) {
          const Vec<D> d = s.box.displacement_exact(s.P.x[i], s.P.x[j]);
          if (dot<D>(d, d) < 1.0) want[{std::min(s.P.id[i], s.P.id[j]), std::max(s.P.id[i], s.P.id[j])}] = 0;
        });
      REQUIRE(want.size() > 100);
      // trial passes change nothing; every accepted pass counts once
      for (int k = 1; k <= 4; ++k) {
        evaluate<D>(*force, s, L, false, false, false);
        evaluate<D>(*force, s, L, false, false, true);
        for (auto& [key, v] : want) v = k;
        CHECK(bonds_of<D>(*force, s, L) == want);
      }
      double count = 0;
      for (double b : s.P.field("bridges")) count += b;
      CHECK(count == 2.0 * static_cast<double>(want.size()));
      // re-sort (reversed order: every index changes) and rebuild: the bonds follow the ids
      std::vector<std::uint32_t> order(s.P.size());
      std::iota(order.rbegin(), order.rend(), 0u);
      s.P.reorder(order);
      L = make_list<D>(s, 1.8, compact, 21);
      L.builds = 2;
      evaluate<D>(*force, s, L, false, false, true);
      for (auto& [key, v] : want) v = 5;
      CHECK(bonds_of<D>(*force, s, L) == want);
      // through the checkpoint state into a new force
      StateArchive a;
      force->save_state(a);
      auto copy = make_force<D, Counter>(s, threads);
      copy->load_state(a);
      evaluate<D>(*copy, s, L, false, false, true);
      evaluate<D>(*force, s, L, false, false, true);
      for (auto& [key, v] : want) v = 6;
      CHECK(bonds_of<D>(*copy, s, L) == want);
      CHECK(bonds_of<D>(*force, s, L) == want);
      // a bonded particle moved far away: its bonds leave the rebuilt list and break (each
      // breaking books 1, half to each particle)
      std::size_t moved = 0;
      for (std::size_t i = 0; i < s.P.size() && moved == 0; ++i) {
        int n = 0;
        for (const auto& [key, v] : want) n += key.first == s.P.id[i] || key.second == s.P.id[i];
        if (n >= 2) moved = i;
      }
      const std::int64_t id = s.P.id[moved];
      std::size_t lost = 0;
      for (auto it = want.begin(); it != want.end();)
        if (it->first.first == id || it->first.second == id) {
          it = want.erase(it);
          ++lost;
        } else {
          it->second = 7;
          ++it;
        }
      REQUIRE(lost >= 2);
      for (int a_ = 0; a_ < D; ++a_) s.P.x[moved][a_] = std::fmod(s.P.x[moved][a_] + 7.0, 14.0);
      auto& diss = s.P.field("dissipated_energy");
      std::fill(diss.begin(), diss.end(), 0.0);
      L = make_list<D>(s, 1.8, compact, 23);
      L.builds = 3;
      evaluate<D>(*force, s, L, false, false, true);
      auto got = bonds_of<D>(*force, s, L);
      // the moved particle may have formed new bonds at its new place (history 1)
      for (auto it = got.begin(); it != got.end();)
        it = (it->first.first == id || it->first.second == id) && it->second == 1.0 ? got.erase(it) : std::next(it);
      CHECK(got == want);
      CHECK(diss[moved] == doctest::Approx(0.5 * static_cast<double>(lost)));
      CHECK(std::accumulate(diss.begin(), diss.end(), 0.0) == doctest::Approx(static_cast<double>(lost)));
    }
}

TEST_CASE("the evaluators' scalar instantiation (evaluate_scalar) equals the layer's lanes") {
  // Two particles at a time: the layer's result for the pair against evaluate_scalar on the
  // same displacement, for the mixture (species 0..2 against each other) and the drag.
  constexpr int D = 3;
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    auto s = random_system<D>(2, 10.0, 100 + trial, true);
    s.P.x[0] = {5.0, 5.0, 5.0};
    s.P.x[1] = {5.0 + 0.9 + 0.8 * std::fabs(u(g)), 5.0 + 0.5 * u(g), 5.0 + 0.5 * u(g)};
    s.P.field(pair::species_field)[0] = trial % 3;
    s.P.field(pair::species_field)[1] = (trial / 3) % 3;
    const PairList L = make_list<D>(s, 2.8, trial % 2 == 1, 1);
    REQUIRE(L.pairs() == 1);
    Vec<D> d;
    for (int a = 0; a < D; ++a) d[a] = s.P.x[0][a] - s.P.x[1][a];
    {
      auto force = make_force<D, Mixture>(s, 1);
      const ForceResult r = evaluate<D>(*force, s, L, true, false);
      const Mixture e{Params{}};
      pair::PairOf<double, D, Mixture> p{};
      p.d = d;
      p.r2 = dot<D>(d, d);
      const auto c = e.coefficients_for(trial % 3, (trial / 3) % 3);
      p.c = c;
      CHECK(pair::evaluate_scalar<D>(e, p, false));
      CHECK(r.energy == doctest::Approx(p.energy).epsilon(1e-14));
      for (int a = 0; a < D; ++a) CHECK(s.P.f[0][a] == doctest::Approx(p.force * d[a]).epsilon(1e-14));
    }
    {
      auto force = make_force<D, Drag>(s, 1);
      const ForceResult r = evaluate<D>(*force, s, L, true, false);
      const Drag e{Params{}};
      pair::PairOf<double, D, Drag> p{};
      p.d = d;
      p.r2 = dot<D>(d, d);
      for (int a = 0; a < D; ++a) p.dv[a] = s.P.v[0][a] - s.P.v[1][a];
      const bool in = pair::evaluate_scalar<D>(e, p, false);
      CHECK(in == (p.r2 < e.rc * e.rc));
      CHECK(r.energy == doctest::Approx(p.energy).epsilon(1e-14));
      for (int a = 0; a < D; ++a) CHECK(s.P.f[0][a] == doctest::Approx(in ? p.force * d[a] + p.fv[a] : 0.0).epsilon(1e-14).scale(1e-300));
    }
  }
}

TEST_CASE("pair::exp is e^x within 2 ulp, with the limits of the doubles' range") {
  std::mt19937_64 g(17);
  std::uniform_real_distribution<double> u(-740.0, 709.0), v(-30.0, 30.0);
  long double worst = 0;
  for (int t = 0; t < 40000; ++t) {
    alignas(64) std::array<double, pair::width> x, y;
    for (auto& a : x) a = t % 2 ? u(g) : v(g);
    pair::exp(pair::real::load_aligned(x.data())).store_aligned(y.data());
    for (int l = 0; l < pair::width; ++l) {
      const long double ref = std::exp(static_cast<long double>(x[l]));
      if (ref < 2.3e-308L) continue;  // (subnormal results: absolute accuracy only)
      worst = std::max(worst, std::fabs(y[l] - ref) / ref);
    }
  }
  MESSAGE("largest relative error " << static_cast<double>(worst));
  CHECK(worst < 2 * 1.12e-16);
  alignas(64) std::array<double, pair::width> x{}, y{};
  const double edge[] = {-INFINITY, -800.0, 0.0, 710.0, INFINITY, NAN, -745.0, 709.7};
  for (int l = 0; l < pair::width; ++l) x[l] = edge[l % 8];
  pair::exp(pair::real::load_aligned(x.data())).store_aligned(y.data());
  for (int l = 0; l < pair::width; ++l) {
    CAPTURE(x[l]);
    if (std::isnan(x[l])) CHECK(std::isnan(y[l]));
    else if (x[l] < -744 && x[l] > -746) CHECK(std::fabs(y[l] - std::exp(-745.0)) <= 1e-323);  // (subnormal)
    else CHECK(y[l] == std::exp(x[l]));
  }
}
