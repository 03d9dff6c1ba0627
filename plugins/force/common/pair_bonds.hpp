#pragma once
// Pair bonds with history (capillary bridges, contacts) kept beside the neighbour list: one flag
// per list entry, so that the force loop finds a pair's state at its own list position (no
// search per pair). The bonds belong to the pair of particle ids: when the list is rebuilt (or
// the particles re-sorted, which forces a rebuild) the flags are carried over to the new list
// by id, once per rebuild. A bonded pair missing from the new list is farther apart than the
// list radius, beyond any rupture distance: it is handed back as lost, by its current particle
// indices (the force decides, at the accepted step, what its rupture dissipated).
#include <algorithm>
#include <cstdint>
#include <modmd/component.hpp>
#include <stdexcept>
#include <vector>

namespace modmd::bonds {

template <int D>
class PairBonds {
 public:
  struct Lost {
    std::uint32_t i, j;  // current particle indices (valid until the next re-sort)
  };

  // Aligns the flags with the current list; call at the start of every compute() and accept().
  void sync(const PairList& L, const Particles<D>& P) {
    if (aligned_ && L.builds == builds_ && P.generation() == generation_ && on_.size() == L.pairs()) {
      if (old_offset_.size() != L.offset.size()) keep_layout(L);  // first call after a restore
      return;
    }
    if (!aligned_) {
      on_.assign(L.pairs(), 0);
    } else {
      remap(L, P);
    }
    keep_layout(L);
    builds_ = L.builds;
    generation_ = P.generation();
    ids_ = P.id;
    aligned_ = true;
  }

  std::vector<std::uint8_t>& on() { return on_; }
  const std::vector<std::uint8_t>& on() const { return on_; }
  std::vector<Lost>& lost() { return lost_; }

  // Checkpoints: the flags exactly as they are (the finder restores its list exactly too), the
  // ids they refer to, and bonds lost at a rebuild but not yet accounted for.
  void save(StateArchive& a) const {
    std::vector<std::uint64_t> idx;
    for (std::size_t k = 0; k < on_.size(); ++k)
      if (on_[k]) idx.push_back(k);
    a.put("bond_entries", std::move(idx));
    a.put("bond_list", std::vector<std::uint64_t>{builds_, generation_, on_.size(), aligned_ ? 1u : 0u});
    a.put("bond_ids", ids_);
    std::vector<std::uint64_t> lost;
    for (const auto& l : lost_) {
      lost.push_back(l.i);
      lost.push_back(l.j);
    }
    a.put("bond_lost", std::move(lost));
  }
  void load(const StateArchive& a) {
    const auto& meta = a.u64("bond_list");
    if (meta.size() != 4) throw std::runtime_error("malformed bond_list");
    builds_ = meta[0];
    generation_ = meta[1];
    on_.assign(meta[2], 0);
    aligned_ = meta[3] != 0;
    for (auto k : a.u64("bond_entries")) {
      if (k >= on_.size()) throw std::runtime_error("bond entry outside the list");
      on_[k] = 1;
    }
    ids_ = a.i64("bond_ids");
    const auto& lost = a.u64("bond_lost");
    lost_.clear();
    for (std::size_t k = 0; k + 1 < lost.size(); k += 2)
      lost_.push_back({static_cast<std::uint32_t>(lost[k]), static_cast<std::uint32_t>(lost[k + 1])});
  }

 private:
  void remap(const PairList& L, const Particles<D>& P) {
    // Old bonds as id pairs, from the old list layout (kept in old_offset_/old_j_).
    std::vector<std::pair<std::int64_t, std::int64_t>> bonds;
    for (std::size_t i = 0; i + 1 < old_offset_.size(); ++i)
      for (std::uint32_t k = old_offset_[i]; k < old_offset_[i + 1]; ++k)
        if (on_[k]) bonds.emplace_back(ids_[i], ids_[old_j_[k]]);
    // id -> new index
    std::int64_t maxid = 0;
    for (auto id : P.id) maxid = std::max(maxid, id);
    index_.assign(static_cast<std::size_t>(maxid) + 1, UINT32_MAX);
    for (std::size_t i = 0; i < P.size(); ++i) index_[static_cast<std::size_t>(P.id[i])] = static_cast<std::uint32_t>(i);
    on_.assign(L.pairs(), 0);
    for (const auto& [a, b] : bonds) {
      const std::uint32_t ia = a <= maxid ? index_[static_cast<std::size_t>(a)] : UINT32_MAX;
      const std::uint32_t ib = b <= maxid ? index_[static_cast<std::size_t>(b)] : UINT32_MAX;
      if (ia == UINT32_MAX || ib == UINT32_MAX) continue;  // particle gone
      if (!mark(L, ia, ib) && !mark(L, ib, ia)) lost_.push_back({ia, ib});
    }
  }
  bool mark(const PairList& L, std::uint32_t i, std::uint32_t j) {
    for (std::uint32_t k = L.offset[i]; k < L.offset[i + 1]; ++k)
      if (L.j[k] == j) {
        on_[k] = 1;
        return true;
      }
    return false;
  }

  // The list layout the flags refer to (to translate them at the next rebuild).
  void keep_layout(const PairList& L) {
    old_offset_ = L.offset;
    old_j_ = L.j;
  }

 private:
  std::vector<std::uint8_t> on_;
  std::vector<std::int64_t> ids_;
  std::vector<std::uint32_t> old_offset_, old_j_, index_;
  std::vector<Lost> lost_;
  std::uint64_t builds_ = 0, generation_ = 0;
  bool aligned_ = false;
};

// Energy, virial and the per-particle energy fields of a bonded pair kernel, on the evaluations
// that ask for them: each pair's energy u goes half to each particle (the "energy" field when
// per-particle energy is requested, the force's own "bridge_energy" field on energy steps).
struct EnergyTally {
  double* pe = nullptr;  // fields::energy, or null
  double* be = nullptr;  // "bridge_energy", or null
  double energy = 0, virial = 0;
  void add(std::size_t i, std::size_t j, double u, double F_times_r) {
    energy += u;
    virial += F_times_r;
    if (pe) {
      pe[i] += 0.5 * u;
      pe[j] += 0.5 * u;
    }
    if (be) {
      be[i] += 0.5 * u;
      be[j] += 0.5 * u;
    }
  }
  void into(ForceResult& out) const {
    out.energy += energy;
    out.virial += virial;
  }
};

}  // namespace modmd::bonds
