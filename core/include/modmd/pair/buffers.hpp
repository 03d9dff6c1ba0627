#pragma once
// Per-thread accumulators of the pair loops. With Newton's third law a row i also writes to
// partners j that other threads' rows write too, so each thread adds into its own array and the
// arrays are summed in thread order afterwards (each thread reduces one range of particles):
// bit-reproducible for a fixed thread count.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "modmd/vec.hpp"

namespace modmd::pair {

// Forces: thread 0 adds into the particles' forces directly, thread t > 0 into its own zeroed
// buffer. A loop that calls reduce_and_clear() on every particle's range (each thread its share)
// and then cleared() leaves the buffers zero, and the next target() need not zero them: the
// zeroing rides on the reduction's pass, split over the threads, instead of costing thread t > 0
// alone a pass over its buffer.
template <int D>
class ThreadForces {
 public:
  // Room for threads - 1 buffers of n vectors. Outside the parallel region.
  void prepare(std::size_t n, int threads) {
    const std::size_t nb = threads > 1 ? static_cast<std::size_t>(threads - 1) : 0;
    buf_.resize(nb);
    zero_.resize(nb, 1);  // (new buffers are zero; resize() zeroes what it adds)
    for (auto& b : buf_) b.resize(n);
  }
  // The array thread t adds to (f for thread 0), zeroed by the thread itself unless known zero.
  Vec<D>* target(int t, Vec<D>* f) {
    if (t == 0) return f;
    const std::size_t s = static_cast<std::size_t>(t - 1);
    auto& b = buf_[s];
    if (!zero_[s]) std::fill(b.begin(), b.end(), Vec<D>{});
    zero_[s] = 0;
    return b.data();
  }
  // f[lo, hi) += the buffers, in thread order, and those entries of the buffers set to zero.
  void reduce_and_clear(Vec<D>* f, std::size_t lo, std::size_t hi) {
    if (lo < hi)
      for (auto& b : buf_) add_and_clear(f[lo].data(), b[lo].data(), D * (hi - lo));
  }
  // After reduce_and_clear() has covered every particle: the buffers are zero.
  void cleared() { std::fill(zero_.begin(), zero_.end(), char{1}); }

 private:
  // f[0, m) += b[0, m), b[0, m) = 0: the arrays do not overlap, so the loop is vectorised.
  static void add_and_clear(double* __restrict f, double* __restrict b, std::size_t m) {
    for (std::size_t i = 0; i < m; ++i) {
      f[i] += b[i];
      b[i] = 0.0;
    }
  }
  std::vector<std::vector<Vec<D>>> buf_;
  std::vector<char> zero_;
};

// Per-particle channels (per-particle energies, extra outputs): S doubles per particle, one
// zeroed array per thread (thread 0 too), summed in thread order into the destination arrays.
class ThreadChannels {
 public:
  void prepare(std::size_t n, std::size_t channels, int threads) {
    n_ = n;
    S_ = channels;
    buf_.resize(static_cast<std::size_t>(threads));
    for (auto& b : buf_) b.assign(n * channels, 0.0);
  }
  std::size_t stride() const { return S_; }
  double* target(int t) { return buf_[static_cast<std::size_t>(t)].data(); }
  // Where a channel goes: particle i's value is added to p[i * stride] and, if given, to
  // also[i * stride].
  struct Dest {
    double* p = nullptr;
    std::size_t stride = 1;
    double* also = nullptr;
  };
  // Channel c of particle i, summed over the threads in thread order, added to dest[c], for
  // i in [lo, hi).
  void reduce(const std::vector<Dest>& dest, std::size_t lo, std::size_t hi) const {
    for (std::size_t c = 0; c < S_; ++c) {
      const Dest& o = dest[c];
      for (std::size_t i = lo; i < hi; ++i) {
        double s = 0;
        for (const auto& b : buf_) s += b[i * S_ + c];
        o.p[i * o.stride] += s;
        if (o.also) o.also[i * o.stride] += s;
      }
    }
  }

 private:
  std::size_t n_ = 0, S_ = 0;
  std::vector<std::vector<double>> buf_;
};

}  // namespace modmd::pair
