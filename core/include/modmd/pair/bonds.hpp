#pragma once
// The pair history of bonded evaluators (capillary bridges, contacts, tangential springs): a flag
// and H values per neighbour-list pair, kept in list order, so that the pair loop finds a pair's
// state at its own position in the list (contiguous per row: no search, no gather). Pairs are
// numbered in list order (the pair ordinal; PairList::offset for the plain form, counted per row
// for the compact one). The bonds belong to the pair of particle ids: when the list is rebuilt or
// the particles re-sorted (which forces a rebuild) the bonds are carried over to the new list by
// id, once per rebuild. A bond missing from the new list is farther apart than the list radius,
// beyond any rupture distance: it is handed back as lost, by its current particle indices, and the
// force decides at the next accepted step what its rupture dissipated. Forming and breaking happen
// only at accepted states (the pair layer's fused pass).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "modmd/pair_list.hpp"
#include "modmd/particles.hpp"
#include "modmd/state.hpp"

namespace modmd::pair {

template <int D, int H>
class Bonds {
 public:
  static constexpr std::size_t pad = 16;  // zero entries after the last pair (chunk loads)
  struct Lost {
    std::uint32_t i, j;  // current particle indices (valid until the next re-sort)
    std::array<double, H> values;
  };

  // Aligns the bonds with the current list; true when they were carried over to a new list (the
  // caller then recounts what it derives from them). Call before every pass over the pairs.
  bool sync(const PairList& L, const Particles<D>& P) {
    if (aligned_ && L.builds == builds_ && P.generation() == generation_ && pairs_ == L.pairs()) {
      if (!layout_) keep_layout(L);  // first pass after a restore
      return false;
    }
    const bool carried = aligned_;
    if (aligned_) remap(L, P);
    else resize(L.pairs());
    keep_layout(L);
    builds_ = L.builds;
    generation_ = P.generation();
    ids_ = P.id;
    aligned_ = true;
    return carried;
  }

  // The pair ordinal of row i's first pair.
  std::uint32_t row_start(const PairList& L, std::size_t i) const { return L.compact ? start_[i] : L.offset[i]; }
  // The compact form's row starts (null for the plain form, whose row starts are its offsets).
  const std::uint32_t* row_start_data(const PairList& L) const { return L.compact ? start_.data() : nullptr; }
  std::uint8_t* flags() { return on_.data(); }
  const std::uint8_t* flags() const { return on_.data(); }
  double* values(int h) { return values_[static_cast<std::size_t>(h)].data(); }
  const double* values(int h) const { return values_[static_cast<std::size_t>(h)].data(); }
  std::size_t size() const { return pairs_; }
  std::vector<Lost>& lost() { return lost_; }

  // Calls f(i, j, ordinal) for every bond of the list the bonds are aligned with.
  template <class F>
  void each(const PairList& L, F&& f) const {
    if (!aligned_ || pairs_ != L.pairs()) return;
    for (std::size_t i = 0; i < L.rows(); ++i) {
      std::uint32_t q = row_start(L, i);
      L.partners(i, [&](std::uint32_t j, bool) {
        if (on_[q]) f(static_cast<std::uint32_t>(i), j, q);
        ++q;
      });
    }
  }

  // Checkpoints: the bonds exactly as they are (the finder restores its list exactly too), the
  // ids they refer to, and bonds lost at a rebuild but not yet accounted for.
  void save(StateArchive& a) const {
    std::vector<std::uint64_t> idx;
    std::vector<double> vals;
    for (std::size_t k = 0; k < pairs_; ++k)
      if (on_[k]) {
        idx.push_back(k);
        for (int h = 0; h < H; ++h) vals.push_back(values_[static_cast<std::size_t>(h)][k]);
      }
    a.put("bond_entries", std::move(idx));
    if constexpr (H > 0) a.put("bond_values", std::move(vals));
    a.put("bond_list", std::vector<std::uint64_t>{builds_, generation_, pairs_, aligned_ ? 1u : 0u});
    a.put("bond_ids", ids_);
    std::vector<std::uint64_t> lost;
    std::vector<double> lost_values;
    for (const auto& l : lost_) {
      lost.push_back(l.i);
      lost.push_back(l.j);
      for (double v : l.values) lost_values.push_back(v);
    }
    a.put("bond_lost", std::move(lost));
    if constexpr (H > 0) a.put("bond_lost_values", std::move(lost_values));
  }
  void load(const StateArchive& a) {
    const auto& meta = a.u64("bond_list");
    if (meta.size() != 4) throw std::runtime_error("malformed bond_list");
    builds_ = meta[0];
    generation_ = meta[1];
    resize(meta[2]);
    aligned_ = meta[3] != 0;
    const auto& entries = a.u64("bond_entries");
    std::vector<double> vals;
    if constexpr (H > 0) vals = a.doubles("bond_values");
    if (vals.size() != entries.size() * H) throw std::runtime_error("malformed bond_values");
    for (std::size_t e = 0; e < entries.size(); ++e) {
      const auto k = entries[e];
      if (k >= pairs_) throw std::runtime_error("bond entry outside the list");
      on_[k] = 1;
      for (int h = 0; h < H; ++h) values_[static_cast<std::size_t>(h)][k] = vals[e * H + static_cast<std::size_t>(h)];
    }
    ids_ = a.i64("bond_ids");
    const auto& lost = a.u64("bond_lost");
    std::vector<double> lost_values;
    if constexpr (H > 0) lost_values = a.doubles("bond_lost_values");
    if (lost_values.size() != lost.size() / 2 * H) throw std::runtime_error("malformed bond_lost_values");
    lost_.clear();
    for (std::size_t k = 0; k + 1 < lost.size(); k += 2) {
      Lost l{static_cast<std::uint32_t>(lost[k]), static_cast<std::uint32_t>(lost[k + 1]), {}};
      for (int h = 0; h < H; ++h) l.values[static_cast<std::size_t>(h)] = lost_values[k / 2 * H + static_cast<std::size_t>(h)];
      lost_.push_back(l);
    }
    layout_ = false;
  }

 private:
  void resize(std::size_t pairs) {
    pairs_ = pairs;
    on_.assign(pairs + pad, 0);
    for (auto& v : values_) v.assign(pairs + pad, 0.0);
  }
  void remap(const PairList& L, const Particles<D>& P) {
    // Old bonds as id pairs, from the old list layout.
    struct Old {
      std::int64_t a, b;
      std::array<double, H> values;
    };
    std::vector<Old> bonds;
    for (std::size_t i = 0; i + 1 < old_start_.size(); ++i)
      for (std::uint32_t k = old_start_[i]; k < old_start_[i + 1]; ++k)
        if (on_[k]) {
          Old o{ids_[i], ids_[old_j_[k]], {}};
          for (int h = 0; h < H; ++h) o.values[static_cast<std::size_t>(h)] = values_[static_cast<std::size_t>(h)][k];
          bonds.push_back(o);
        }
    std::int64_t maxid = 0;
    for (auto id : P.id) maxid = std::max(maxid, id);
    index_.assign(static_cast<std::size_t>(maxid) + 1, UINT32_MAX);
    for (std::size_t i = 0; i < P.size(); ++i) index_[static_cast<std::size_t>(P.id[i])] = static_cast<std::uint32_t>(i);
    resize(L.pairs());
    count_rows(L);
    for (const auto& o : bonds) {
      const std::uint32_t ia = o.a >= 0 && o.a <= maxid ? index_[static_cast<std::size_t>(o.a)] : UINT32_MAX;
      const std::uint32_t ib = o.b >= 0 && o.b <= maxid ? index_[static_cast<std::size_t>(o.b)] : UINT32_MAX;
      if (ia == UINT32_MAX || ib == UINT32_MAX) continue;  // particle gone
      std::uint32_t k = find(L, ia, ib);
      if (k == UINT32_MAX) k = find(L, ib, ia);
      if (k == UINT32_MAX) {
        lost_.push_back({ia, ib, o.values});
        continue;
      }
      on_[k] = 1;
      for (int h = 0; h < H; ++h) values_[static_cast<std::size_t>(h)][k] = o.values[static_cast<std::size_t>(h)];
    }
  }
  // The ordinal of pair (i, j) in row i, or UINT32_MAX.
  std::uint32_t find(const PairList& L, std::uint32_t i, std::uint32_t j) const {
    std::uint32_t q = row_start(L, i), found = UINT32_MAX;
    L.partners(i, [&](std::uint32_t p, bool) {
      if (p == j && found == UINT32_MAX) found = q;
      ++q;
    });
    return found;
  }
  // The compact form's pair ordinals per row.
  void count_rows(const PairList& L) {
    if (!L.compact) return;
    start_.resize(L.rows() + 1);
    start_[0] = 0;
    for (std::size_t i = 0; i < L.rows(); ++i) start_[i + 1] = start_[i] + L.row_pairs(i);
  }
  // The list layout the bonds refer to (to translate them at the next rebuild).
  void keep_layout(const PairList& L) {
    count_rows(L);
    old_start_.resize(L.rows() + 1);
    old_j_.resize(L.pairs());
    for (std::size_t i = 0; i <= L.rows(); ++i) old_start_[i] = L.compact ? start_[i] : L.offset[i];
    for (std::size_t i = 0; i < L.rows(); ++i) {
      std::uint32_t q = old_start_[i];
      L.partners(i, [&](std::uint32_t j, bool) { old_j_[q++] = j; });
    }
    layout_ = true;
  }

  std::vector<std::uint8_t> on_;
  std::array<std::vector<double>, H> values_;
  std::vector<std::int64_t> ids_;
  std::vector<std::uint32_t> start_, old_start_, old_j_, index_;
  std::vector<Lost> lost_;
  std::uint64_t builds_ = 0, generation_ = 0;
  std::size_t pairs_ = 0;
  bool aligned_ = false, layout_ = false;
};

}  // namespace modmd::pair
