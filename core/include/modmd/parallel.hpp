#pragma once
// Threads and SIMD for the hot loops of plugins (docs/performance.md).
//
// Threads: OpenMP. The pipeline sets the thread count once, before step 0, from `[run] threads`
// (else OMP_NUM_THREADS, else 1: resolve_threads); a plugin's loop opens `#pragma omp parallel`
// and asks thread_count(). Work is split into fixed contiguous ranges (split_rows), never
// scheduled dynamically, and per-thread partial sums are combined in thread order, so a run is
// bit-reproducible for a fixed thread count; between counts only the floating-point summation
// order differs.
//
// SIMD: kernels written for AVX-512 carry __attribute__((target("avx512f,avx512dq,avx512vl"))) and are
// chosen at run time when cpu_has_avx512() says the processor has them, so one portable build
// runs everywhere (MODMD_NO_AVX512=1 in the environment forces the portable kernels).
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

// True when the processor has AVX-512 F, DQ and VL and MODMD_NO_AVX512 is not set.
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
// with about equal numbers of entries: range t is [bounds[t], bounds[t+1]).
inline void split_rows(const std::uint32_t* offset, std::size_t n, int parts, std::vector<std::size_t>& bounds) {
  bounds.assign(static_cast<std::size_t>(parts) + 1, n);
  bounds[0] = 0;
  const double total = n ? static_cast<double>(offset[n] - offset[0]) + static_cast<double>(n) : 0.0;
  std::size_t i = 0;
  for (int t = 1; t < parts; ++t) {
    // rows weigh their entries plus one (the row's own work)
    const double target = total * t / parts;
    while (i < n && static_cast<double>(offset[i] - offset[0]) + static_cast<double>(i) < target) ++i;
    bounds[static_cast<std::size_t>(t)] = i;
  }
}

// Per-thread force buffers for half-list pair loops: with Newton's third law a row i also
// writes f[j] for partners j that other threads own. Thread 0 adds into the particles' forces
// directly, thread t > 0 into its own zeroed buffer; reduce() then adds the buffers in thread
// order (parallel over particles). Allocated once, resized only when N or the count changes.
// A loop that calls reduce_and_clear() on every particle's range (each thread its share) and
// then cleared() leaves the buffers zero, and the next target() need not zero them: the zeroing
// then rides on the reduction's pass, split over the threads, instead of costing thread t > 0
// alone a pass over its buffer (in.lj, 2 threads: the workers waited for it at the barrier).
template <int D>
class ForceScratch {
 public:
  // Makes room for `threads` - 1 buffers of n zeroed vectors. Call outside the parallel region.
  void prepare(std::size_t n, int threads) {
    const std::size_t nb = threads > 1 ? static_cast<std::size_t>(threads - 1) : 0;
    buf_.resize(nb);
    zero_.resize(nb, 1);  // (new buffers are zero; resize() zeroes what it adds)
    for (auto& b : buf_) b.resize(n);
  }
  // The array thread t adds its forces to: `f` for thread 0. Zeroes the buffer unless it is
  // known to be zero (inside the parallel region, by the thread itself: first touch on its own
  // memory).
  Vec<D>* target(int t, Vec<D>* f) {
    if (t == 0) return f;
    const std::size_t s = static_cast<std::size_t>(t - 1);
    auto& b = buf_[s];
    if (!zero_[s]) std::fill(b.begin(), b.end(), Vec<D>{});
    zero_[s] = 0;
    return b.data();
  }
  // Adds the buffers into f, particles [lo, hi) (each thread calls it for its share after a
  // barrier).
  void reduce(Vec<D>* f, std::size_t lo, std::size_t hi) const {
    for (const auto& b : buf_)
      for (std::size_t i = lo; i < hi; ++i)
        for (int k = 0; k < D; ++k) f[i][k] += b[i][k];
  }
  // reduce(), and the buffers' entries [lo, hi) set to zero. Same sums, same order.
  void reduce_and_clear(Vec<D>* f, std::size_t lo, std::size_t hi) {
    for (auto& b : buf_)
      for (std::size_t i = lo; i < hi; ++i)
        for (int k = 0; k < D; ++k) {
          f[i][k] += b[i][k];
          b[i][k] = 0.0;
        }
  }
  // After reduce_and_clear() has covered every particle (outside the parallel region): the
  // buffers are zero.
  void cleared() { std::fill(zero_.begin(), zero_.end(), char{1}); }
  std::size_t bytes() const {
    std::size_t s = 0;
    for (const auto& b : buf_) s += b.capacity() * sizeof(Vec<D>);
    return s;
  }

 private:
  std::vector<std::vector<Vec<D>>> buf_;
  std::vector<char> zero_;  // buffer known to be zero
};

// [lo, hi) of n items for thread t of T (contiguous, fixed).
inline void thread_range(std::size_t n, int t, int T, std::size_t& lo, std::size_t& hi) {
  lo = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(T);
  hi = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(T);
}

}  // namespace modmd
