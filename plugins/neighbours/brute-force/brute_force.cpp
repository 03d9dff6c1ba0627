// All pairs, O(N^2), rebuilt before every force evaluation with the exact cutoff: the reference
// the cell list is tested against.
#include <modmd/pair_list.hpp>
#include <modmd/plugin.hpp>

namespace {
using namespace modmd;

template <int D>
class BruteForce final : public NeighbourFinder<D> {
 public:
  explicit BruteForce(const Params&) {}
  double setup(const SetupContext<D>&, double cutoff) override {
    list_.radius = cutoff;
    return cutoff;
  }
  bool needs_rebuild(const Particles<D>&, const Box<D>&) override { return true; }
  void build(const Particles<D>& p, const Box<D>& box) override {
    const std::size_t n = p.size();
    const double r2 = list_.radius * list_.radius;
    list_.offset.resize(n + 1);
    list_.image.resize(n);
    list_.j.clear();
    std::vector<std::uint32_t> wrapped;
    for (std::size_t i = 0; i < n; ++i) {
      list_.offset[i] = static_cast<std::uint32_t>(list_.j.size());
      wrapped.clear();
      for (std::size_t j = i + 1; j < n; ++j) {
        const Vec<D> d = box.displacement_exact(p.x[i], p.x[j]);
        if (dot<D>(d, d) >= r2) continue;
        bool plain = true;  // is the plain difference the nearest image? (see PairList)
        for (int k = 0; k < D; ++k) plain &= d[k] == p.x[i][k] - p.x[j][k];
        (plain ? list_.j : wrapped).push_back(static_cast<std::uint32_t>(j));
      }
      list_.image[i] = static_cast<std::uint32_t>(list_.j.size());
      list_.j.insert(list_.j.end(), wrapped.begin(), wrapped.end());
    }
    list_.offset[n] = static_cast<std::uint32_t>(list_.j.size());
    ++list_.builds;
  }
  const PairList& pairs() const override { return list_; }
  // Rebuilt at every evaluation: only the build counter carries over.
  void save_state(StateArchive& a) const override { a.put_count("builds", list_.builds); }
  void load_state(const StateArchive& a) override { list_.builds = a.count("builds"); }

 private:
  PairList list_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{"brute-force", modmd::Kind::NeighbourFinder, "1.0",
                                   "all pairs, O(N^2), rebuilt at every evaluation: the reference for tests",
                                   {}, modmd::factory2<BruteForce>(), modmd::factory3<BruteForce>()})
