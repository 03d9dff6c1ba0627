// Crystal lattices filling a periodic box: fcc, bcc, sc (3D); square, hexagonal (2D).
#include <algorithm>
#include <cmath>
#include <modmd/plugin.hpp>
#include <string>
#include <vector>

namespace {
using namespace modmd;

struct Basis {
  std::vector<std::vector<double>> sites;  // in units of the cell edges
  std::vector<double> aspect;              // cell edge / a per axis
};

Basis basis_of(const std::string& name) {
  if (name == "sc") return {{{0, 0, 0}}, {1, 1, 1}};
  if (name == "bcc") return {{{0, 0, 0}, {0.5, 0.5, 0.5}}, {1, 1, 1}};
  if (name == "fcc") return {{{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}}, {1, 1, 1}};
  if (name == "square") return {{{0, 0}}, {1, 1}};
  // hexagonal (triangular) lattice in a rectangular a x sqrt(3) a cell with two sites
  return {{{0, 0}, {0.5, 0.5}}, {1, std::sqrt(3.0)}};
}

template <int D>
class Lattice final : public Initializer<D> {
 public:
  explicit Lattice(const Params& p) : type_(p.string("lattice")), mass_(p.number("mass")) {
    const bool ok3 = type_ == "fcc" || type_ == "bcc" || type_ == "sc";
    if (D == 3 && !ok3) throw ParamError("lattice", "in 3D use fcc, bcc or sc");
    if (D == 2 && ok3) throw ParamError("lattice", "in 2D use square or hexagonal");
    const auto c = p.integers("cells");
    for (int k = 0; k < D; ++k) cells_[k] = static_cast<int>(c[k]);
    if (p.has("density") == p.has("spacing"))
      throw ParamError(p.has("density") ? "spacing" : "density", "give exactly one of 'density' and 'spacing'");
    if (p.has("density")) density_ = p.number("density");
    if (p.has("spacing")) spacing_ = p.number("spacing");
    if (p.has("count")) count_ = p.integer("count");
  }
  Requirements requirements() const override { return {}; }

  void apply(InitContext<D>& ctx) override {
    const Layout lay = layout();
    const Basis& b = lay.basis;
    const std::size_t nsites = lay.sites;
    const double a = lay.a;
    set_box(lay, ctx.box, ctx.box_set);
    std::array<int, D> c{};
    const std::size_t ncells = [&] {
      std::size_t n = 1;
      for (int k = 0; k < D; ++k) n *= static_cast<std::size_t>(cells_[k]);
      return n;
    }();
    // vacancies: keep `count` sites chosen uniformly (partial Fisher-Yates on the site indices)
    std::vector<char> keep(nsites, 1);
    if (count_ > 0 && static_cast<std::size_t>(count_) < nsites) {
      std::vector<std::size_t> idx(nsites);
      for (std::size_t q = 0; q < nsites; ++q) idx[q] = q;
      const std::size_t remove = nsites - static_cast<std::size_t>(count_);
      for (std::size_t q = 0; q < remove; ++q) {
        const std::size_t r = q + static_cast<std::size_t>(ctx.rng.uniform() * static_cast<double>(nsites - q));
        std::swap(idx[q], idx[std::min(r, nsites - 1)]);
        keep[idx[q]] = 0;
      }
    }
    std::size_t site = 0;
    // z slowest, x fastest, like LAMMPS' create_atoms: neighbours in space are close in memory.
    for (std::size_t idx = 0; idx < ncells; ++idx) {
      std::size_t r = idx;
      for (int k = 0; k < D; ++k) {
        c[k] = static_cast<int>(r % static_cast<std::size_t>(cells_[k]));
        r /= static_cast<std::size_t>(cells_[k]);
      }
      for (const auto& s : b.sites) {
        if (!keep[site++]) continue;
        Vec<D> x;
        for (int k = 0; k < D; ++k) x[k] = (c[k] + s[k]) * a * b.aspect[k];
        ctx.particles.add(x, Vec<D>{}, 1.0 / mass_);
      }
    }
  }
  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override {
    const Layout lay = layout();
    set_box(lay, ctx.box, ctx.box_set);
    return count_ > 0 ? static_cast<std::size_t>(count_) : lay.sites;
  }

 private:
  struct Layout {
    Basis basis;
    std::size_t sites;  // of the full lattice
    double a;           // lattice constant
  };
  Layout layout() const {
    Layout lay{basis_of(type_), 0, 0};
    const Basis& b = lay.basis;
    double cell_volume_over_a = 1;  // volume of one cell / a^D
    for (int k = 0; k < D; ++k) cell_volume_over_a *= b.aspect[k];
    lay.sites = b.sites.size();
    for (int k = 0; k < D; ++k) lay.sites *= static_cast<std::size_t>(cells_[k]);
    if (count_ > 0 && static_cast<std::size_t>(count_) > lay.sites)
      throw ParamError("count", "count (" + std::to_string(count_) + ") exceeds the " + std::to_string(lay.sites) +
                                    " lattice sites; use more cells");
    // density = sites per cell / cell volume  ->  a; with count, density is that of the kept
    // particles, so the full lattice is denser by nsites / count
    const double site_density =
        count_ > 0 ? density_ * static_cast<double>(lay.sites) / static_cast<double>(count_) : density_;
    lay.a = spacing_ > 0 ? spacing_
                         : std::pow(static_cast<double>(b.sites.size()) / (site_density * cell_volume_over_a), 1.0 / D);
    return lay;
  }
  void set_box(const Layout& lay, Box<D>& box, bool& box_set) const {
    Vec<D> L;
    std::array<bool, D> periodic;
    for (int k = 0; k < D; ++k) {
      L[k] = cells_[k] * lay.a * lay.basis.aspect[k];
      periodic[k] = true;
    }
    box.set(L, periodic);
    box_set = true;
  }
  std::string type_;
  double mass_;
  std::array<int, D> cells_{};
  double density_ = 0, spacing_ = 0;
  std::int64_t count_ = 0;  // 0: every site
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "lattice", modmd::Kind::Initializer, "1.0",
    "particles on a crystal lattice (fcc, bcc, sc; square, hexagonal); sets a periodic box",
    {modmd::param_string("lattice", std::nullopt, "lattice type", {"fcc", "bcc", "sc", "square", "hexagonal"}),
     modmd::param_ints("cells", std::nullopt, "unit cells per axis", -1, 1),
     modmd::optional_param(modmd::positive(
         modmd::param_float("density", std::nullopt, "1/length^D", "number density; sets the lattice constant"))),
     modmd::optional_param(modmd::positive(
         modmd::param_float("spacing", std::nullopt, "length", "lattice constant (instead of density)"))),
     modmd::optional_param(modmd::param_int(
         "count", std::nullopt,
         "keep this many sites, chosen at random (vacancies); 'density' is then the density of the kept particles",
         1)),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass"))},
    modmd::factory2<Lattice>(), modmd::factory3<Lattice>()})
