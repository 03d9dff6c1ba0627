// Fuzz harness: the extended-XYZ reader of the from-file initializer. The input is the file;
// it is read for a 2D and a 3D scene, first and last frame, and placed into its box
// (placement.hpp). Only ParamError (the reader's diagnostics) may leave the reader; anything
// else aborts.
#include <modmd/error.hpp>
#include <fstream>
#include <string>

#include "harness.hpp"
#include "placement.hpp"
#include "readers.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string file = modmd::fuzz::scratch_file(".xyz");
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  for (int dim : {2, 3})
    for (std::int64_t frame : {std::int64_t{0}, std::int64_t{-1}}) {
      try {
        auto r = modmd::from_file::open_xyz(file, dim, frame);
        const bool radius = r->has_radius();
        const auto f = r->read();
        // What the initializer relies on: one entry per particle and dimension.
        if (f.x.size() != f.n * static_cast<std::size_t>(dim) ||
            (!f.v.empty() && f.v.size() != f.x.size()) || (radius != !f.radius.empty() && f.n > 0) ||
            (!f.radius.empty() && f.radius.size() != f.n) || (!f.id.empty() && f.id.size() != f.n) ||
            (f.edges && f.edges->size() != static_cast<std::size_t>(dim)) ||
            f.periodic.size() != static_cast<std::size_t>(dim)) {
          std::fprintf(stderr, "modmd fuzz (xyz): inconsistent frame data\n");
          std::abort();
        }
        modmd::fuzz::check_placement(f, dim, *r);
      } catch (const modmd::ParamError&) {
      } catch (const std::exception& e) {
        modmd::fuzz::unexpected_exception("xyz", &e);
      } catch (...) {
        modmd::fuzz::unexpected_exception("xyz", nullptr);
      }
    }
  return 0;
}
