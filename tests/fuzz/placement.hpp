// Shared by the xyz and h5md harnesses: a frame that the reader returned, placed into its own
// box (from_file::place_in_box) as the initializer does, without and with wrap = true. Only
// ParamError may leave it; after a wrap every position along a periodic axis lies in [0, L),
// with one image counter per particle and axis.
#pragma once
#include <cstdio>
#include <cstdlib>
#include <modmd/error.hpp>

#include "readers.hpp"

namespace modmd::fuzz {

inline void check_placement(const from_file::FrameData& frame, int dim, const from_file::Reader& reader) {
  if (!frame.edges) return;
  const auto d = static_cast<std::size_t>(dim);
  for (const bool wrap : {false, true}) {
    from_file::FrameData f = frame;
    try {
      from_file::place_in_box(f, *f.edges, f.periodic, wrap, reader);
    } catch (const ParamError&) {
      continue;
    }
    if (f.x.size() != frame.x.size() || (!f.image.empty() && f.image.size() != f.x.size())) {
      std::fprintf(stderr, "modmd fuzz: place_in_box changed the shape of the frame\n");
      std::abort();
    }
    for (std::size_t i = 0; i < f.n; ++i)
      for (std::size_t k = 0; k < d; ++k) {
        const double x = f.x[i * d + k], L = (*f.edges)[k];
        if (f.periodic[k] && !(x >= 0 && x < L)) {
          std::fprintf(stderr, "modmd fuzz: position %g outside [0, %g) after place_in_box (wrap = %d)\n", x, L, wrap);
          std::abort();
        }
      }
  }
}

}  // namespace modmd::fuzz
