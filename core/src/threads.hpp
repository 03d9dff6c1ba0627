#pragma once
// The pipeline's per-step array work, split over the run's threads (large arrays only: below
// parallel_min the fork costs more than the loop). resolve_threads (modmd/parallel.hpp) is
// defined in threads.cpp.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "modmd/parallel.hpp"

namespace modmd {

// dst = src.
template <class T>
void parallel_copy(std::vector<T>& dst, const std::vector<T>& src) {
  dst.resize(src.size());
  const std::size_t n = src.size();
  T* d = dst.data();
  const T* s = src.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) d[i] = s[i];
}

// dst1 = src1 and dst2 = src2 in one parallel region (each region is a fork and a join).
template <class T>
void parallel_copy_both(std::vector<T>& dst1, const std::vector<T>& src1, std::vector<T>& dst2,
                        const std::vector<T>& src2) {
  dst1.resize(src1.size());
  dst2.resize(src2.size());
  const std::size_t n = std::min(src1.size(), src2.size());
  T *a = dst1.data(), *b = dst2.data();
  const T *x = src1.data(), *y = src2.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = x[i];
    b[i] = y[i];
  }
}

// Every element of dst = value.
template <class T>
void parallel_fill(std::vector<T>& dst, const T& value) {
  const std::size_t n = dst.size();
  T* d = dst.data();
#pragma omp parallel for schedule(static) if (n >= parallel_min)
  for (std::size_t i = 0; i < n; ++i) d[i] = value;
}

}  // namespace modmd
