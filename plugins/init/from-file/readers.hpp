// The readers of the from-file initializer, callable on a file path without the plugin machinery
// (the fuzz harnesses in tests/fuzz use them directly). Errors are ParamError("path" | "frame" |
// "format", message naming the file and line).
#pragma once
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <modmd/h5md_reader.hpp>

namespace modmd::from_file {

// One frame as read from a file, for `dim` dimensions: per-particle arrays of dim components.
using FrameData = ParticleFrame;

// The constructor (open_*) peeks at the file (frames, columns, which datasets exist) so that
// has_radius() is known before the particles are read; read() reads the chosen frame.
class Reader {
 public:
  virtual ~Reader() = default;
  virtual bool has_radius() const = 0;
  virtual FrameData read() const = 0;
  // Where particle i of the frame is in the file, for messages ("run.xyz:14").
  virtual std::string where(std::size_t i) const = 0;
};

// `frame`: 0 is the first, negative counts from the end. `dim`: 2 or 3.
std::unique_ptr<Reader> open_xyz(const std::string& file, int dim, std::int64_t frame);
std::unique_ptr<Reader> open_h5md(const std::string& file, int dim, std::int64_t frame);

// Along a periodic axis a position must lie in the box, [0, L): modmd writes positions so, and
// one far outside is a broken file (wrapped, x = 1e17 in a box of length 10 would be any point
// of it). ParamError("path") at the first that does not, unless `wrap`: then positions are
// wrapped into the box and the image counters (created if the file has none) count the box
// lengths crossed, unless a counter would overflow. `lengths`, `periodic`: the box, one entry
// per dimension.
void place_in_box(FrameData& f, const std::vector<double>& lengths, const std::vector<bool>& periodic, bool wrap,
                  const Reader& reader);

std::string lower(std::string_view s);

}  // namespace modmd::from_file
