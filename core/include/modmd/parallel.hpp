#pragma once
// Threads for the loops of the SDK's pair layer (modmd/pair.hpp), the neighbour finders and the
// pipeline's per-particle passes.
//
// OpenMP. The pipeline sets the run's thread count once, before step 0, from `[run] threads`
// (else OMP_NUM_THREADS, else 1: resolve_threads), and hands it with the balance setting to
// every component in its SetupContext (Threads). Work that sums is split into contiguous ranges
// (split_rows, RowSplit), never scheduled dynamically, and per-thread partial sums are combined
// in thread order, so a run is bit-reproducible for a fixed thread count; between counts only the
// floating-point summation order differs. (A loop whose answer does not depend on the order,
// such as the cell list's exact rebuild test, an "and" over its movers, may be dynamic.)
// `[run] balance = "measured"` (RowSplit) trades that reproducibility for ranges that follow
// the threads' measured speeds.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "modmd/vec.hpp"

namespace modmd {

inline int thread_count() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

// Sets the thread count of the run: `requested` if > 0, else OMP_NUM_THREADS if set, else 1.
// Returns the count in effect. (Defined in the core library.)
int resolve_threads(int requested);

// Element-wise loops over n items (the result does not depend on the split): f(i) for every i,
// on the run's threads when n is large enough to pay for the fork.
inline constexpr std::size_t parallel_min = 8192;
template <class F>
void parallel_for(std::size_t n, F&& f) {
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) f(i);
}

// True when the processor has AVX-512 F, DQ and VL and MODMD_NO_AVX512 is not set (the neighbour
// finders' kernels; the pair layer is built once per instruction-set level instead, see
// docs/writing-plugins.md).
inline bool cpu_has_avx512() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool yes = [] {
    const char* off = std::getenv("MODMD_NO_AVX512");
    if (off && *off && *off != '0') return false;
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
  }();
  return yes;
#else
  return false;
#endif
}

// Splits rows 0..n-1 of a compressed-row list (offset[0..n]) into `parts` contiguous ranges
// with about equal numbers of entries: range t is [bounds[t], bounds[t+1]). With `share`
// (parts fractions adding up to 1) range t gets share[t] of the entries instead.
inline void split_rows(const std::uint32_t* offset, std::size_t n, int parts, std::vector<std::size_t>& bounds,
                       const double* share = nullptr) {
  bounds.assign(static_cast<std::size_t>(parts) + 1, n);
  bounds[0] = 0;
  const double total = n ? static_cast<double>(offset[n] - offset[0]) + static_cast<double>(n) : 0.0;
  // rows weigh their entries plus one (the row's own work); the weight before row i grows with i
  const auto before = [&](std::size_t i) { return static_cast<double>(offset[i] - offset[0]) + static_cast<double>(i); };
  std::size_t i = 0;
  double at = 0;
  for (int t = 1; t < parts; ++t) {
    if (share) at += share[t - 1];
    const double target = share ? total * at : total * t / parts;
    // the first row from i on whose weight before it reaches the target (a binary search)
    std::size_t lo = i, hi = n;
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo) / 2;
      if (before(mid) < target) lo = mid + 1;
      else hi = mid;
    }
    bounds[static_cast<std::size_t>(t)] = i = lo;
  }
}

// [lo, hi) of n items for thread t of T (contiguous, fixed).
inline void thread_range(std::size_t n, int t, int T, std::size_t& lo, std::size_t& hi) {
  lo = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T);
  hi = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
}

// The rows of a half-list loop split over T threads (contiguous ranges, as split_rows), and
// with `[run] balance = "measured"` moved towards the threads that were faster: each thread's
// busy time in the loop (begin() .. end(), its own rows only, not the barrier) gives its speed
// in entries per second, and the shares follow the speeds (an exponential average over
// evaluations, so one interrupted evaluation does not swing them). Where the cores differ in
// speed (virtual machines whose cores are shared, for minutes at a time; docs/performance.md)
// the fixed split waits for the slower one. The split
// then depends on timing, so the forces are reproducible only up to the summation order: that
// is why it is not the default. With "fixed" begin() / end() / update() do nothing (unless the
// loop's result does not depend on the split: RowSplit(true)).
class RowSplit {
 public:
  // `always`: follow the measured speeds whatever the setting, for loops whose result does not
  // depend on the split (the cell list's build: the same list from any ranges).
  explicit RowSplit(bool always = false) : always_(always) {}
  // `[run] balance = "measured"` (Threads::measured), given at setup.
  void set_measured(bool measured) { setting_ = measured; }
  // bounds[t] .. bounds[t + 1]: thread t's rows.
  void split(const std::uint32_t* offset, std::size_t n, int T, std::vector<std::size_t>& bounds) {
    prepare(T);
    split_rows(offset, n, T, bounds, measured_ ? share_.data() : nullptr);
  }
  // The same for n rows of about equal work: thread_range() when fixed.
  void split_even(std::size_t n, int T, std::vector<std::size_t>& bounds) {
    prepare(T);
    bounds.assign(static_cast<std::size_t>(T) + 1, n);
    bounds[0] = 0;
    double at = 0;
    for (int t = 1; t < T; ++t) {
      const auto u = static_cast<std::size_t>(t);
      std::size_t lo, hi;
      thread_range(n, t, T, lo, hi);  // (fixed)
      if (measured_) {
        at += share_[u - 1];
        lo = std::clamp(static_cast<std::size_t>(at * static_cast<double>(n) + 0.5), bounds[u - 1], n);
      }
      bounds[u] = lo;
    }
  }
  void update_even(const std::vector<std::size_t>& bounds) { update(nullptr, bounds); }
  // Thread t starts / ends its rows (inside the parallel region).
  void begin(int t) {
    if (measured_) busy_[static_cast<std::size_t>(t)] = wtime();
  }
  void end(int t) {
    if (measured_) busy_[static_cast<std::size_t>(t)] = wtime() - busy_[static_cast<std::size_t>(t)];
  }
  // After the region: the new shares from this evaluation's speeds (offset: the list the rows
  // were split by; nullptr: split_even's rows of equal weight).
  void update(const std::uint32_t* offset, const std::vector<std::size_t>& bounds) {
    if (!measured_) return;
    speed_.assign(share_.size(), 0.0);
    for (std::size_t t = 0; t < share_.size(); ++t) {
      speed_[t] = static_cast<double>(bounds[t + 1] - bounds[t]);
      if (offset) speed_[t] += static_cast<double>(offset[bounds[t + 1]] - offset[bounds[t]]);
    }
    record(speed_, busy_);
  }
  // The shares from entries done and seconds taken per thread (update(); tests feed it directly).
  void record(const std::vector<double>& entries, const std::vector<double>& seconds) {
    const std::size_t T = share_.size();
    double sum = 0;
    std::vector<double>& v = rate_of_;
    v.assign(T, 0.0);
    for (std::size_t t = 0; t < T; ++t) {
      if (!(seconds[t] > 0) || !(entries[t] > 0)) return;  // (too little to measure: keep the shares)
      v[t] = entries[t] / seconds[t];
      sum += v[t];
    }
    // the shares the speeds ask for, none below a quarter of the equal one (normalised: a fifth
    // at least), then averaged over ~5 evaluations
    double norm = 0;
    for (std::size_t t = 0; t < T; ++t) norm += v[t] = std::max(v[t] / sum, 0.25 / static_cast<double>(T));
    for (std::size_t t = 0; t < T; ++t) share_[t] = (1 - rate) * share_[t] + rate * v[t] / norm;
  }
  const std::vector<double>& shares() const { return share_; }
  static constexpr double rate = 0.2;

 private:
  void prepare(int T) {
    measured_ = T > 1 && (always_ || setting_);
    if (share_.size() != static_cast<std::size_t>(T)) {
      share_.assign(static_cast<std::size_t>(T), 1.0 / T);
      busy_.assign(static_cast<std::size_t>(T), 0.0);
    }
  }
  static double wtime() {
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return 0.0;
#endif
  }
  bool always_ = false, setting_ = false, measured_ = false;
  std::vector<double> share_, busy_, speed_, rate_of_;
};

}  // namespace modmd
