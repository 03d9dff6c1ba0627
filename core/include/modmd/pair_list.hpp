#pragma once
// The neighbour list a neighbour finder builds and the pair layer (modmd/pair.hpp) walks. Pair
// forces written as evaluators never see it; its forms are shared only by the finders and the
// layer. A force that is not written as an evaluator reads it through partners(), which works for
// every form.
#include <cstdint>
#include <vector>

namespace modmd {

// A half neighbour list in compressed-row form: the partners of particle i are
// j[offset[i]] ... j[offset[i+1]-1]; each unordered pair appears once. The list holds every pair
// closer than `radius` = largest pair cutoff + skin at build time.
// Each row is split at image[i]: for partners j[offset[i]] ... j[image[i]-1] the plain
// difference x_i - x_j is already the nearest image; only j[image[i]] ... j[offset[i+1]-1] need
// Box::minimum_image. This stays true until the next build because positions are wrapped only
// right before a build and the periodic box is at least 2 * radius long: a pair whose image
// would change is then farther apart than the cutoff either way.
//
// Compact form (compact == true; the finder chooses it for large systems, where it halves the
// list's memory traffic): j is empty, offset and image count 16-bit words of `code`, and each
// part of a row (plain, then across a face) holds its partners, in the same order as the plain
// form would, as offsets from a base: a word w != 0x8000, read as a signed 16-bit number, means
// j = base + w; the word 0x8000 (escape) is followed by two words with j itself (low half first),
// and base becomes j + bias. base starts at i + bias in each part, so a word reaches
// i - 16383 ... i + 49151: a half stencil of particles in cell order mostly lies ahead of i.
// Partners close in memory to i (particles in lattice or cell order) mostly fit in one word: 2
// bytes per pair instead of 4. The words of a chunk decode independently of each other (no
// running sum), so a kernel decodes 8 at once.
struct PairList {
  std::vector<std::uint32_t> offset;  // size N+1
  std::vector<std::uint32_t> image;   // size N: start of the partners that need minimum_image
  std::vector<std::uint32_t> j;
  bool compact = false;
  std::vector<std::uint16_t> code;  // compact form: the rows' words, then 8 spare zero words
  std::size_t count = 0;            // compact form: number of pairs
  double radius = 0;
  std::uint64_t builds = 0;      // incremented at each rebuild
  std::uint64_t candidates = 0;  // candidate pairs the last build examined (0 if not counted)
  std::size_t cells = 0;         // cells of the last build (0 if the finder has none)
  double stencil = 0;            // mean number of cells in a half stencil, the own cell included
  std::size_t rows() const { return offset.empty() ? 0 : offset.size() - 1; }
  std::size_t pairs() const { return compact ? count : j.size(); }
  // Calls f(j, across_face) for the partners of row i, in list order (either form).
  template <class F>
  void partners(std::size_t i, F&& f) const {
    if (!compact) {
      for (std::uint32_t q = offset[i]; q < offset[i + 1]; ++q) f(j[q], q >= image[i]);
      return;
    }
    for (int part = 0; part < 2; ++part) {
      const std::uint32_t q0 = part ? image[i] : offset[i], q1 = part ? offset[i + 1] : image[i];
      std::uint32_t base = start(i);
      for (std::uint32_t q = q0; q < q1;) f(decode(code.data(), q, base), part == 1);
    }
  }
  // Number of partners of row i (either form).
  std::uint32_t row_pairs(std::size_t i) const {
    if (!compact) return offset[i + 1] - offset[i];
    std::uint32_t n = 0;
    for (std::uint32_t q = offset[i]; q < offset[i + 1]; ++n) q += code[q] == escape ? 3 : 1;
    return n;
  }
  static constexpr std::uint16_t escape = 0x8000;
  static constexpr std::uint32_t bias = 16384;  // base - i at the start of a part
  // The base at the start of each part of row i.
  static std::uint32_t start(std::size_t i) { return static_cast<std::uint32_t>(i) + bias; }
  // The words of one part of a row: partners p[0..n), from `base` on (start(i) for a part's
  // first; it is left where the part ends). w needs room for 3 n. Returns the words written.
  static std::size_t encode(const std::uint32_t* p, std::size_t n, std::uint32_t& base, std::uint16_t* w) {
    std::size_t k = 0;
    for (std::size_t q = 0; q < n; ++q) {
      const std::uint32_t jq = p[q];
      const std::int64_t d = static_cast<std::int64_t>(jq) - static_cast<std::int64_t>(base);
      if (d >= -32767 && d <= 32767) {
        w[k++] = static_cast<std::uint16_t>(static_cast<std::int16_t>(d));
      } else {
        w[k++] = escape;
        w[k++] = static_cast<std::uint16_t>(jq & 0xFFFFu);
        w[k++] = static_cast<std::uint16_t>(jq >> 16);
        base = jq + bias;
      }
    }
    return k;
  }
  // One partner from word q on (q advances by 1 or 3; an escape moves base).
  static std::uint32_t decode(const std::uint16_t* c, std::uint32_t& q, std::uint32_t& base) {
    const std::uint16_t w = c[q];
    if (w != escape) {
      ++q;
      return base + static_cast<std::uint32_t>(static_cast<std::int32_t>(static_cast<std::int16_t>(w)));
    }
    const std::uint32_t j = escaped(c, q);
    q += 3;
    base = j + bias;
    return j;
  }
  // The partner of the escape at word q.
  static std::uint32_t escaped(const std::uint16_t* c, std::uint32_t q) {
    return static_cast<std::uint32_t>(c[q + 1]) | (static_cast<std::uint32_t>(c[q + 2]) << 16);
  }
};

}  // namespace modmd
