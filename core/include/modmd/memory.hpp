#pragma once
// Large arrays on transparent huge pages. The pair loops gather positions from all over arrays
// of 10^6 - 10^7 particles; with 4 kB pages most of those gathers also miss the TLB, with 2 MB
// pages far fewer do (docs/performance.md). With
// the kernel's THP setting "madvise" (Debian's default) a range gets huge pages only if asked
// before its pages are first touched; glibc serves blocks this large with mmap, untouched, so
// reserving, advising and then filling works. Below 2 MB nothing is done; errors (no THP) are
// ignored: the advice is only a hint.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>
#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace modmd {

inline void advise_huge_pages(const void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t huge = std::uintptr_t{1} << 21;
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + huge - 1) & ~(huge - 1);
  const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(huge - 1);
  if (b > a) madvise(reinterpret_cast<void*>(a), b - a, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}

// v.reserve(n), with the new block (if one is allocated and it is large) advised before use.
template <class T>
void reserve_large(std::vector<T>& v, std::size_t n) {
  if (n <= v.capacity()) return;
  if (n * sizeof(T) < (std::size_t{1} << 21)) {
    v.reserve(n);
    return;
  }
  std::vector<T> w;
  w.reserve(n);
  advise_huge_pages(w.data(), n * sizeof(T));
  w.insert(w.end(), v.begin(), v.end());
  v.swap(w);
}

// v.resize(n, value) growing geometrically (as std::vector does) through reserve_large.
template <class T>
void resize_large(std::vector<T>& v, std::size_t n, const T& value = T()) {
  if (n > v.capacity()) reserve_large(v, std::max(n, 2 * v.capacity()));
  v.resize(n, value);
}

}  // namespace modmd
