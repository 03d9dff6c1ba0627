#pragma once
// A 64-bit checksum of bytes fed in pieces (journal_vfd.cpp: the output's journal;
// checkpoint.cpp: the checkpoint's groups). Not cryptographic: it tells intact data from data
// that a kill cut short, a crash tore or a disk changed.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace modmd {

inline std::uint64_t get64(const unsigned char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// Four 64-bit multiply-rotate lanes over 32-byte blocks; the value depends on the bytes and
// their number only, not on how they were cut into pieces.
class Checksum {
 public:
  void add(const unsigned char* p, std::size_t n) {
    len_ += n;
    while (nt_ > 0 && n > 0) {
      tail_[nt_++] = *p++;
      --n;
      if (nt_ == 32) {
        block(tail_);
        nt_ = 0;
      }
    }
    if (n == 0) return;  // (all of it went into the tail)
    for (; n >= 32; p += 32, n -= 32) block(p);
    std::memcpy(tail_, p, n);
    nt_ = n;
  }
  std::uint64_t value() const {
    std::uint64_t l[4] = {lane_[0], lane_[1], lane_[2], lane_[3]};
    unsigned char last[32] = {};
    std::memcpy(last, tail_, nt_);
    for (int k = 0; k < 4; ++k) l[k] = mix(l[k], get64(last + 8 * k));
    std::uint64_t h = len_;
    for (int k = 0; k < 4; ++k) h = (h ^ l[k]) * 0x9E3779B97F4A7C15ULL;
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDULL;
    return h ^ (h >> 33);
  }

 private:
  static std::uint64_t mix(std::uint64_t h, std::uint64_t w) {
    w *= 0x87C37B91114253D5ULL;
    w = (w << 31) | (w >> 33);
    h ^= w * 0x4CF5AD432745937FULL;
    return ((h << 27) | (h >> 37)) * 5 + 0x52DCE729;
  }
  void block(const unsigned char* p) {
    for (int k = 0; k < 4; ++k) lane_[k] = mix(lane_[k], get64(p + 8 * k));
  }
  std::uint64_t lane_[4] = {1, 2, 3, 4};
  std::uint64_t len_ = 0;
  unsigned char tail_[32] = {};
  std::size_t nt_ = 0;
};

}  // namespace modmd
