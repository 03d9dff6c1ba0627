// Particles and the box from a file: extended XYZ (the ASE/OVITO dialect) or H5MD (as modmd
// writes it). The constructor peeks at the file (frames, columns, which datasets exist) so that
// requirements() can tell whether radii come with it; apply() (and plan(), for validation) reads
// the chosen frame.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <modmd/plugin.hpp>
#include <string>
#include <vector>

#include "readers.hpp"

namespace {
using namespace modmd;
using namespace modmd::from_file;
namespace fs = std::filesystem;

// ---- the component ------------------------------------------------------------------------------

enum class Format { ExtXyz, H5md };

Format format_of(const std::string& path, const std::string& format) {
  if (format == "extxyz") return Format::ExtXyz;
  if (format == "h5md") return Format::H5md;
  const std::string ext = lower(fs::path(path).extension().string());
  if (ext == ".xyz" || ext == ".extxyz") return Format::ExtXyz;
  if (ext == ".h5" || ext == ".h5md") return Format::H5md;
  throw ParamError("format", fmt::format("cannot tell the format of '{}' from its extension{}; name it .xyz/.extxyz "
                                         "or .h5/.h5md, or set format = \"extxyz\" or \"h5md\"",
                                         path, ext.empty() ? std::string() : " '" + ext + "'"));
}

template <int D>
class FromFile final : public Initializer<D> {
 public:
  explicit FromFile(const Params& p) : path_(p.string("path")), mass_(p.number("mass")), wrap_(p.boolean("wrap")) {
    if (path_.empty()) throw ParamError("path", "is empty: give the file to read");
    const std::int64_t frame = p.integer("frame");
    if (format_of(path_, p.string("format")) == Format::ExtXyz)
      reader_ = open_xyz(path_, D, frame);
    else
      reader_ = open_h5md(path_, D, frame);
  }

  Requirements requirements() const override {
    Requirements r;
    if (reader_->has_radius()) r.provides.push_back(fields::radius);
    return r;
  }

  void apply(InitContext<D>& ctx) override {
    const FrameData f = frame(ctx.box, ctx.box_set);
    auto& P = ctx.particles;
    const std::size_t first = P.size();
    const auto d = static_cast<std::size_t>(D);
    for (std::size_t i = 0; i < f.n; ++i) {
      Vec<D> x{}, v{};
      for (std::size_t k = 0; k < d; ++k) {
        x[k] = f.x[i * d + k];
        if (!f.v.empty()) v[k] = f.v[i * d + k];
      }
      P.add(x, v, 1.0 / mass_);
    }
    if (!f.radius.empty()) {
      auto& R = P.field(fields::radius);
      for (std::size_t i = 0; i < f.n; ++i) R[first + i] = f.radius[i];
    }
    if (!f.id.empty()) {
      for (std::size_t i = 0; i < f.n; ++i) P.id[first + i] = f.id[i];
      std::vector<std::int64_t> ids = P.id;
      std::sort(ids.begin(), ids.end());
      const auto dup = std::adjacent_find(ids.begin(), ids.end());
      if (dup != ids.end())
        throw ParamError("path", fmt::format("'{}': the particle id {} occurs twice{}", path_, *dup,
                                             first > 0 ? " (in the file or among the particles of an earlier "
                                                         "initializer)"
                                                       : ""));
      P.set_next_id(ids.back() + 1);
    }
    if (P.has_image() && !f.image.empty())
      for (std::size_t i = 0; i < f.n; ++i)
        for (std::size_t k = 0; k < d; ++k) P.image[first + i][k] = f.image[i * d + k];
  }

  std::optional<std::size_t> plan(PlanContext<D>& ctx) const override { return frame(ctx.box, ctx.box_set).n; }

 private:
  // The chosen frame, checked against the box it sets (or the one set before).
  FrameData frame(Box<D>& box, bool& box_set) const {
    FrameData f = reader_->read();
    if (f.edges) {
      Vec<D> L;
      std::array<bool, D> per;
      for (int k = 0; k < D; ++k) {
        L[k] = (*f.edges)[static_cast<std::size_t>(k)];
        per[k] = f.periodic[static_cast<std::size_t>(k)];
      }
      box.set(L, per);
      box_set = true;
    } else if (!box_set) {
      throw ParamError("path", fmt::format("'{}' has no box (no Lattice= in extended XYZ, no box edges in H5MD); "
                                           "add a [box] section with lengths",
                                           path_));
    }
    const std::vector<double> lengths(box.lengths().begin(), box.lengths().end());
    const std::vector<bool> periodic(box.periodic().begin(), box.periodic().end());
    place_in_box(f, lengths, periodic, wrap_, *reader_);
    return f;
  }

  std::string path_;
  double mass_;
  bool wrap_;
  std::unique_ptr<Reader> reader_;
};
}  // namespace

MODMD_PLUGIN(modmd::PluginManifest{
    "from-file", modmd::Kind::Initializer, "1.0",
    "particles and the box from an extended XYZ or H5MD file (one frame)",
    {modmd::param_string("path", std::nullopt, "file to read; relative paths are relative to the working directory"),
     modmd::param_int("frame", -1, "frame to read; negative counts from the end (-1: the last)"),
     modmd::param_string("format", "auto", "file format; auto: .xyz/.extxyz are extended XYZ, .h5/.h5md are H5MD",
                         {"auto", "extxyz", "h5md"}),
     modmd::positive(modmd::param_float("mass", 1.0, "mass", "particle mass")),
     modmd::param_bool("wrap", false,
                       "wrap positions outside the box into it along periodic axes (the image counters count the box "
                       "lengths); false: such a position is an error")},
    modmd::factory2<FromFile>(), modmd::factory3<FromFile>()})
