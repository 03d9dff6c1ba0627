// Extended XYZ and H5MD readers of the from-file initializer (see readers.hpp).
#include "readers.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <modmd/box.hpp>
#include <modmd/dimension.hpp>
#include <modmd/error.hpp>
#include <modmd/h5md_reader.hpp>
#include <modmd/input_file.hpp>

namespace modmd::from_file {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

namespace {
namespace fs = std::filesystem;

// ---- helpers ------------------------------------------------------------------------------------

[[noreturn]] void cannot_open(const std::string& file, const std::string& why) {
  throw ParamError("path", cannot_open_message(file, why));
}
[[noreturn]] void cannot_open(const std::string& file, int err) { cannot_open(file, std::strerror(err)); }

// Before any open(): a FIFO would block the reader, a device such as /dev/zero never ends.
void check_readable_file(const std::string& file) {
  if (const std::string why = input_file_problem(file); !why.empty()) cannot_open(file, why);
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Whitespace-separated tokens of s (views into s).
void split_ws(std::string_view s, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i])) ++i;
    const std::size_t b = i;
    while (i < s.size() && !is_space(s[i])) ++i;
    if (i > b) out.push_back(s.substr(b, i - b));
  }
}

bool parse_double(std::string_view t, double& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && p == t.data() + t.size();
}

template <class Int>
bool parse_int(std::string_view t, Int& v) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return false;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && p == t.data() + t.size();
}

// "[[1, 0], [0, 1]]" -> "  1  0    0  1  ": list punctuation of comment-line values as blanks.
std::string list_text(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '[' || c == ']' || c == '{' || c == '}') c = ' ';
  return s;
}

const char* axis(int k) { return k == 0 ? "x" : k == 1 ? "y" : "z"; }

// ---- extended XYZ -------------------------------------------------------------------------------
// line 1: atom count; line 2: key=value pairs (Lattice, Properties, pbc, ...); then one line per
// atom with the columns that Properties lists. Frames are concatenated.
class XyzReader final : public Reader {
 public:
  XyzReader(std::string file, int dim, std::int64_t frame) : file_(std::move(file)), dim_(dim) {
    check_readable_file(file_);
    std::ifstream in(file_, std::ios::binary);
    if (!in) cannot_open(file_, errno != 0 ? errno : EIO);
    {
      char sig[8] = {};
      in.read(sig, sizeof sig);
      if (in.gcount() == 8 && std::memcmp(sig, "\x89HDF\r\n\x1a\n", 8) == 0)
        throw ParamError("format", fmt::format("'{}' is an HDF5 file, not extended XYZ; set format = \"h5md\"", file_));
      in.clear();
      in.seekg(0);
    }
    // Index the frames: where each starts and how many atoms it has.
    struct Start {
      std::streamoff offset;
      std::size_t line;
      std::size_t n;
    };
    std::vector<Start> starts;
    std::string s;
    std::size_t line = 0;
    for (;;) {
      const std::streamoff off = in.tellg();
      if (!std::getline(in, s)) break;
      ++line;
      const std::string_view t = trim(s);
      if (t.empty()) continue;  // blank lines between frames or at the end
      std::size_t n = 0;
      if (!parse_int(t, n))
        fail(line, fmt::format("expected the number of atoms of frame {} (an integer >= 0), found '{}'",
                               starts.size(), shown(t)));
      starts.push_back({off, line, n});
      if (!std::getline(in, s))
        fail(line + 1, fmt::format("the file ends before the comment line of frame {}", starts.size() - 1));
      ++line;
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::getline(in, s))
          fail(line + 1, fmt::format("the file ends inside frame {}: expected {} atom lines, found {}",
                                     starts.size() - 1, n, i));
        ++line;
      }
    }
    if (starts.empty()) throw ParamError("path", fmt::format("'{}' is empty: no extended XYZ frame in it", file_));
    const auto nf = static_cast<std::int64_t>(starts.size());
    if (frame < -nf || frame >= nf)
      throw ParamError("frame", fmt::format("frame {} does not exist: '{}' has {} frame{} (0 ... {}, or -{} ... -1 "
                                            "counting from the end)",
                                            frame, file_, nf, nf == 1 ? "" : "s", nf - 1, nf));
    const Start& st = starts[static_cast<std::size_t>(frame < 0 ? nf + frame : frame)];
    offset_ = st.offset;
    line_ = st.line;
    n_ = st.n;
    in.clear();
    in.seekg(offset_);
    std::getline(in, s);  // the count
    std::getline(in, s);  // the comment line
    parse_header(s, line_ + 1);
  }

  bool has_radius() const override { return radius_ >= 0; }
  std::string where(std::size_t i) const override { return fmt::format("{}:{}", file_, line_ + 2 + i); }

  FrameData read() const override {
    std::ifstream in(file_, std::ios::binary);
    if (!in) cannot_open(file_, errno != 0 ? errno : EIO);
    in.seekg(offset_);
    std::string s;
    std::getline(in, s);
    std::getline(in, s);
    FrameData f;
    f.n = n_;
    const auto d = static_cast<std::size_t>(dim_);
    f.x.resize(n_ * d);
    if (velo_ >= 0) f.v.resize(n_ * d);
    if (radius_ >= 0) f.radius.resize(n_);
    if (id_ >= 0) f.id.resize(n_);
    std::vector<std::string_view> tok;
    for (std::size_t i = 0; i < n_; ++i) {
      const std::size_t ln = line_ + 2 + i;
      if (!std::getline(in, s)) fail(ln, "the file ends early (did it change while modmd was reading it?)");
      split_ws(s, tok);
      if (tok.size() != ncols_)
        fail(ln, fmt::format("expected {} columns ({}), found {}", ncols_, columns(), tok.size()));
      if (pos_ >= 0) vector_column(props_[static_cast<std::size_t>(pos_)], tok, ln, &f.x[i * d]);
      if (velo_ >= 0) vector_column(props_[static_cast<std::size_t>(velo_)], tok, ln, &f.v[i * d]);
      if (radius_ >= 0) {
        const Prop& p = props_[static_cast<std::size_t>(radius_)];
        double r = 0;
        if (!parse_double(tok[p.first], r) || !std::isfinite(r) || r < 0)
          fail(ln, fmt::format("column {} (radius): expected a number >= 0, found '{}'", p.first + 1,
                               shown(tok[p.first])));
        f.radius[i] = r;
      }
      if (id_ >= 0) {
        const Prop& p = props_[static_cast<std::size_t>(id_)];
        if (!parse_int(tok[p.first], f.id[i]))
          fail(ln, fmt::format("column {} (id): expected an integer, found '{}'", p.first + 1, shown(tok[p.first])));
      }
    }
    f.edges = edges_;
    f.periodic = periodic_;
    return f;
  }

 private:
  struct Prop {
    std::string name;
    char type;  // S, R, I, L
    int count;
    std::size_t first;  // index of its first column
  };

  [[noreturn]] void fail(std::size_t line, const std::string& msg) const {
    throw ParamError("path", fmt::format("{}:{}: {}", file_, line, msg));
  }

  std::string columns() const {
    std::vector<std::string> v;
    for (const auto& p : props_) v.push_back(fmt::format("{}:{}:{}", p.name, p.type, p.count));
    return fmt::format("{}", fmt::join(v, ":"));
  }

  // Reads the `count` numbers of a pos/velo column into out[0..dim); in 2D a third component
  // must be 0.
  void vector_column(const Prop& p, const std::vector<std::string_view>& tok, std::size_t ln, double* out) const {
    for (int k = 0; k < p.count; ++k) {
      const std::string_view t = tok[p.first + static_cast<std::size_t>(k)];
      double value = 0;
      if (!parse_double(t, value) || !std::isfinite(value))
        fail(ln, fmt::format("column {} ({} {}): expected a finite number, found '{}'",
                             p.first + static_cast<std::size_t>(k) + 1, p.name, axis(k), shown(t)));
      if (k < dim_) {
        out[k] = value;
      } else if (value != 0.0) {
        fail(ln, fmt::format("{} z = {} but the scene is two-dimensional ([system] dimension = 2); a 2D file "
                             "must have z = 0 (or only 2 components: {}:R:2)",
                             p.name, value, p.name));
      }
    }
  }

  // The comment line: key=value pairs separated by blanks; values may be "quoted", {braced} or
  // [bracketed]; a key without '=' is a flag. Keys are matched case-insensitively.
  std::vector<std::pair<std::string, std::string>> key_values(std::string_view c, std::size_t ln) const {
    std::vector<std::pair<std::string, std::string>> kv;
    std::size_t i = 0;
    auto quoted = [&](char close) {  // "..." with \ escapes, or {...} / [...] (may nest)
      const char open = c[i];
      std::string v;
      int depth = 0;
      ++i;  // the opening character
      while (i < c.size() && (c[i] != close || depth > 0)) {
        if (close == '"' && c[i] == '\\' && i + 1 < c.size()) ++i;
        else if (close != '"' && c[i] == open) ++depth;
        else if (close != '"' && c[i] == close) --depth;
        v += c[i++];
      }
      if (i >= c.size())
        fail(ln, fmt::format("unterminated {} in the comment line", close == '"' ? "quote" : "bracket"));
      ++i;  // the closing character
      return v;
    };
    while (i < c.size()) {
      while (i < c.size() && is_space(c[i])) ++i;
      if (i >= c.size()) break;
      std::string key;
      if (c[i] == '"') {
        key = quoted('"');
      } else {
        while (i < c.size() && !is_space(c[i]) && c[i] != '=') key += c[i++];
      }
      std::size_t j = i;
      while (j < c.size() && is_space(c[j])) ++j;
      if (j < c.size() && c[j] == '=') {
        i = j + 1;
        while (i < c.size() && is_space(c[i])) ++i;
        std::string value;
        if (i < c.size() && c[i] == '"') value = quoted('"');
        else if (i < c.size() && c[i] == '{') value = quoted('}');
        else if (i < c.size() && c[i] == '[') value = quoted(']');
        else
          while (i < c.size() && !is_space(c[i])) value += c[i++];
        kv.emplace_back(lower(key), value);
      } else {
        kv.emplace_back(lower(key), "T");
      }
    }
    return kv;
  }

  void parse_header(const std::string& comment, std::size_t ln) {
    const auto kv = key_values(comment, ln);
    auto find = [&](const char* key) -> const std::string* {
      for (const auto& [k, v] : kv)
        if (k == key) return &v;
      return nullptr;
    };

    // Properties: name:type:count triples.
    const std::string* pr = find("properties");
    const std::string props = pr ? *pr : "species:S:1:pos:R:3";  // the extxyz default
    std::vector<std::string> parts;
    for (std::size_t b = 0;;) {
      const std::size_t e = props.find(':', b);
      parts.push_back(props.substr(b, e == std::string::npos ? std::string::npos : e - b));
      if (e == std::string::npos) break;
      b = e + 1;
    }
    if (parts.size() % 3 != 0)
      fail(ln, fmt::format("Properties must be name:type:count triples (e.g. species:S:1:pos:R:3), found '{}'",
                           shown(props)));
    std::size_t col = 0;
    for (std::size_t t = 0; t < parts.size(); t += 3) {
      Prop p;
      p.name = parts[t];
      const std::string type = lower(parts[t + 1]);
      if (p.name.empty() || type.size() != 1 || std::string_view("sril").find(type[0]) == std::string_view::npos)
        fail(ln, fmt::format("Properties entry '{}:{}:{}': expected name:type:count with type S, R, I or L",
                             parts[t], parts[t + 1], parts[t + 2]));
      p.type = static_cast<char>(std::toupper(static_cast<unsigned char>(type[0])));
      if (!parse_int(parts[t + 2], p.count) || p.count < 1)
        fail(ln, fmt::format("Properties entry '{}:{}:{}': the count must be an integer >= 1", parts[t],
                             parts[t + 1], parts[t + 2]));
      for (const auto& q : props_)
        if (q.name == p.name) fail(ln, fmt::format("Properties lists the column '{}' twice", p.name));
      p.first = col;
      col += static_cast<std::size_t>(p.count);
      props_.push_back(std::move(p));
    }
    ncols_ = col;
    auto index_of = [&](const char* name) {
      for (std::size_t k = 0; k < props_.size(); ++k)
        if (props_[k].name == name) return static_cast<int>(k);
      return -1;
    };
    pos_ = index_of("pos");
    velo_ = index_of("velo");
    radius_ = index_of("radius");
    id_ = index_of("id");
    if (pos_ < 0)
      fail(ln, fmt::format("Properties has no 'pos' column (the positions, e.g. pos:R:3); the columns are {}",
                           columns()));
    auto expect = [&](int idx, char type, bool vector) {
      if (idx < 0) return;
      const Prop& p = props_[static_cast<std::size_t>(idx)];
      const bool count_ok = vector ? (p.count == dim_ || (dim_ == 2 && p.count == 3)) : p.count == 1;
      if (p.type != type || !count_ok) {
        const std::string want = vector ? (dim_ == 3 ? fmt::format("{}:{}:3", p.name, type)
                                                     : fmt::format("{0}:{1}:2 or {0}:{1}:3", p.name, type))
                                        : fmt::format("{}:{}:1", p.name, type);
        fail(ln, fmt::format("Properties column {}:{}:{}: expected {}", p.name, p.type, p.count, want));
      }
    };
    expect(pos_, 'R', true);
    expect(velo_, 'R', true);
    expect(radius_, 'R', false);
    expect(id_, 'I', false);

    // Lattice="a1x a1y a1z a2x a2y a2z a3x a3y a3z" (rows are the cell vectors).
    if (const std::string* lat = find("lattice")) {
      const std::string text = list_text(*lat);
      std::vector<std::string_view> tok;
      split_ws(text, tok);
      std::vector<double> m;
      for (auto t : tok) {
        double value = 0;
        if (!parse_double(t, value) || !std::isfinite(value))
          fail(ln, fmt::format("Lattice: expected numbers, found '{}'", shown(t)));
        m.push_back(value);
      }
      const std::size_t rows = m.size() == 9 ? 3 : (dim_ == 2 && m.size() == 4) ? 2 : 0;
      if (rows == 0)
        fail(ln, fmt::format("Lattice must have 9 numbers (the three cell vectors{}), found {}",
                             dim_ == 2 ? "; in 2D also 4" : "", m.size()));
      for (std::size_t r = 0; r < rows; ++r)
        for (std::size_t k = 0; k < rows; ++k)
          if (r != k && m[r * rows + k] != 0.0)
            fail(ln, fmt::format("the Lattice is not orthorhombic (entry {} of cell vector a{} is {}); modmd "
                                 "boxes are orthorhombic: every off-diagonal Lattice entry must be 0",
                                 axis(static_cast<int>(k)), r + 1, m[r * rows + k]));
      std::vector<double> edges;
      for (int k = 0; k < dim_; ++k) {
        const double L = m[static_cast<std::size_t>(k) * (rows + 1)];
        if (!(L > 0))
          fail(ln, fmt::format("Lattice: the box length along {} must be positive, found {}", axis(k), L));
        edges.push_back(L);
      }
      edges_ = std::move(edges);
    }

    // pbc="T T T" (default: periodic along every axis).
    periodic_.assign(static_cast<std::size_t>(dim_), true);
    if (const std::string* pbc = find("pbc")) {
      std::vector<std::string_view> tok;
      const std::string text = list_text(*pbc);
      split_ws(text, tok);
      if (!(tok.size() == static_cast<std::size_t>(dim_) || (dim_ == 2 && tok.size() == 3)))
        fail(ln, fmt::format("pbc must have {} entries (T or F), found '{}'", dim_ == 3 ? "3" : "2 or 3", shown(*pbc)));
      for (std::size_t k = 0; k < static_cast<std::size_t>(dim_); ++k) {
        const std::string t = lower(tok[k]);
        if (t == "t" || t == "true" || t == "1") periodic_[k] = true;
        else if (t == "f" || t == "false" || t == "0") periodic_[k] = false;
        else fail(ln, fmt::format("pbc entries must be T or F, found '{}'", shown(tok[k])));
      }
    }
  }

  std::string file_;
  int dim_;
  std::streamoff offset_ = 0;  // of the count line of the chosen frame
  std::size_t line_ = 0;       // its line number
  std::size_t n_ = 0;
  std::vector<Prop> props_;
  std::size_t ncols_ = 0;
  int pos_ = -1, velo_ = -1, radius_ = -1, id_ = -1;  // indices into props_, -1: absent
  std::optional<std::vector<double>> edges_;
  std::vector<bool> periodic_;
};

// ---- H5MD ---------------------------------------------------------------------------------------

// f(), with the core reader's errors as ParamError("frame") when the frame asked for is at
// fault, ParamError("path") otherwise.
template <class F>
auto checked(F&& f) {
  try {
    return f();
  } catch (const H5mdReadError& e) {
    throw ParamError(e.cause == H5mdReadError::Cause::frame ? "frame" : "path", e.what());
  }
}

// The core's reader of one frame of /particles/all (modmd/h5md_reader.hpp).
class H5mdReader final : public Reader {
 public:
  H5mdReader(const std::string& file, int dim, std::int64_t frame)
      : reader_(checked([&] { return H5mdFrameReader(file, dim, frame); })), file_(file) {}

  bool has_radius() const override { return reader_.has_radius(); }
  std::string where(std::size_t i) const override {
    return fmt::format("{}: {} frame {}, row {}", file_, reader_.position_path(), reader_.frame_index(), i);
  }
  FrameData read() const override {
    return checked([&] { return reader_.read(); });
  }

 private:
  H5mdFrameReader reader_;
  std::string file_;
};
}  // namespace

namespace {
template <int D>
void place_in(FrameData& f, const Box<D>& box, bool wrap, const Reader& reader) {
  const auto d = static_cast<std::size_t>(D);
  constexpr double max_image = std::numeric_limits<std::int32_t>::max();
  for (std::size_t i = 0; i < f.n; ++i) {
    bool inside = true;
    for (int k = 0; k < D; ++k) {
      const double x = f.x[i * d + static_cast<std::size_t>(k)], L = box.length(k);
      if (!box.periodic(k) || (x >= 0 && x < L)) continue;
      if (!wrap)
        throw ParamError("path", fmt::format("{}: particle {} is outside the box: {} = {} is not in [0, {}) (a periodic "
                                             "axis); set wrap = true to wrap positions into the box",
                                             reader.where(i), i, axis(k), x, L));
      const double crossed = std::floor(x / L) + (f.image.empty() ? 0.0 : f.image[i * d + static_cast<std::size_t>(k)]);
      if (!(std::fabs(crossed) <= max_image))
        throw ParamError("path", fmt::format("{}: particle {}: {} = {} is {:.3g} box lengths from the box, too far to "
                                             "wrap (its image counter would overflow)",
                                             reader.where(i), i, axis(k), x, std::floor(x / L)));
      inside = false;
    }
    if (inside) continue;
    if (f.image.empty()) f.image.assign(f.n * d, 0);
    Vec<D> x;
    IVec<D> image;
    for (std::size_t k = 0; k < d; ++k) {
      x[k] = f.x[i * d + k];
      image[k] = f.image[i * d + k];
    }
    box.wrap(x, image);
    for (std::size_t k = 0; k < d; ++k) {
      f.x[i * d + k] = x[k];
      f.image[i * d + k] = image[k];
    }
  }
}
template <int D>
Box<D> box_of(const std::vector<double>& lengths, const std::vector<bool>& periodic) {
  Vec<D> L;
  std::array<bool, D> per;
  for (std::size_t k = 0; k < static_cast<std::size_t>(D); ++k) {
    L[k] = lengths[k];
    per[k] = periodic[k];
  }
  return Box<D>(L, per);
}
}  // namespace

void place_in_box(FrameData& f, const std::vector<double>& lengths, const std::vector<bool>& periodic, bool wrap,
                  const Reader& reader) {
  with_dimension(static_cast<int>(lengths.size()),
                 [&](auto d) { place_in<d()>(f, box_of<d()>(lengths, periodic), wrap, reader); });
}

std::unique_ptr<Reader> open_xyz(const std::string& file, int dim, std::int64_t frame) {
  return std::make_unique<XyzReader>(file, dim, frame);
}
std::unique_ptr<Reader> open_h5md(const std::string& file, int dim, std::int64_t frame) {
  return std::make_unique<H5mdReader>(file, dim, frame);
}

}  // namespace modmd::from_file
