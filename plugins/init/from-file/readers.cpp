// Extended XYZ and H5MD readers of the from-file initializer (see readers.hpp).
#include "readers.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <hdf5.h>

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
#include <modmd/error.hpp>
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
  const fs::path p(file);
  std::string where;
  if (p.is_relative()) {
    std::error_code ec;
    const fs::path cwd = fs::current_path(ec);
    if (!ec) where = fmt::format(" (relative to the working directory {})", cwd.string());
  }
  throw ParamError("path", fmt::format("cannot open '{}'{}: {}", file, where, why));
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

// Owns an HDF5 identifier.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer c) : id_(id), close_(c) {}
  Hid(Hid&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      close_ = o.close_;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  Closer close_ = nullptr;
};

// Silences HDF5's error printing while it lives (errors become exceptions with the file name).
class Quiet {
 public:
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

std::string shape_text(const std::vector<hsize_t>& d) { return fmt::format("[{}]", fmt::join(d, ", ")); }

// Reads /particles/all of an H5MD file. Every element (position, velocity, ...) may be
// time-dependent (a group with step, time, value) or time-independent (a plain dataset). Records
// of time-dependent elements are matched to the chosen position frame by step.
class H5mdReader final : public Reader {
 public:
  H5mdReader(std::string file, int dim, std::int64_t frame) : file_(std::move(file)), dim_(dim) {
    Quiet quiet;
    const Hid f = open();
    const Hid all = group(f.get(), "particles/all");
    const Hid box = group(all.get(), "box", "/particles/all/box");

    // box attributes: dimension and boundary
    if (H5Aexists(box.get(), "dimension") <= 0)
      fail("/particles/all/box has no 'dimension' attribute (not an H5MD file?)");
    {
      const Hid a(H5Aopen(box.get(), "dimension", H5P_DEFAULT), H5Aclose);
      const Hid sp(H5Aget_space(a.get()), H5Sclose);
      int d = 0;
      if (H5Sget_simple_extent_npoints(sp.get()) != 1 || H5Aread(a.get(), H5T_NATIVE_INT, &d) < 0)
        fail("cannot read the attribute /particles/all/box/dimension (expected one integer)");
      if (d != dim_)
        fail(fmt::format("the file is {}-dimensional (/particles/all/box dimension = {}) but the scene is "
                         "{}-dimensional ([system] dimension = {})",
                         d, d, dim_, dim_));
    }
    periodic_ = boundary(box.get());

    auto pos = element(all.get(), "position", H5T_FLOAT);
    if (!pos) fail("has no /particles/all/position (no positions to read)");
    const auto rec = record(*pos);
    if (rec.size() != 2 || rec[1] != static_cast<hsize_t>(dim_))
      fail(fmt::format("{} has records of shape {}; expected [N, {}]", pos->path, shape_text(rec), dim_));
    n_ = static_cast<std::size_t>(rec[0]);
    const auto nf = static_cast<std::int64_t>(frames(*pos));
    if (nf == 0) fail(fmt::format("{} has no frames (was the run stopped before the first one?)", pos->path));
    if (frame < -nf || frame >= nf)
      throw ParamError("frame", fmt::format("frame {} does not exist: '{}' has {} position frame{} (0 ... {}, or "
                                            "-{} ... -1 counting from the end)",
                                            frame, file_, nf, nf == 1 ? "" : "s", nf - 1, nf));
    frame_ = static_cast<hsize_t>(frame < 0 ? nf + frame : frame);
    const auto steps = steps_of(*pos);
    if (!steps.empty()) step_ = steps[frame_];
    has_radius_ = exists(all.get(), "radius");
  }

  bool has_radius() const override { return has_radius_; }
  std::string where(std::size_t i) const override {
    return fmt::format("{}: /particles/all/position frame {}, row {}", file_, frame_, i);
  }

  FrameData read() const override {
    Quiet quiet;
    const Hid f = open();
    const Hid all = group(f.get(), "particles/all");
    const Hid box = group(all.get(), "box", "/particles/all/box");
    FrameData out;
    out.n = n_;
    const auto n = static_cast<hsize_t>(n_), d = static_cast<hsize_t>(dim_);

    auto pos = element(all.get(), "position", H5T_FLOAT);
    if (!pos) fail("has no /particles/all/position");
    expect_record(*pos, {n, d});
    out.x.resize(n_ * d);
    read_record(*pos, frame_, H5T_NATIVE_DOUBLE, out.x.data());
    for (double x : out.x)
      if (!std::isfinite(x)) fail(fmt::format("{} holds non-finite positions in frame {}", pos->path, frame_));

    if (auto vel = element(all.get(), "velocity", H5T_FLOAT)) {
      expect_record(*vel, {n, d});
      out.v.resize(n_ * d);
      read_record(*vel, index_for(*vel), H5T_NATIVE_DOUBLE, out.v.data());
      for (double v : out.v)
        if (!std::isfinite(v)) fail(fmt::format("{} holds non-finite velocities", vel->path));
    }
    if (has_radius_) {
      auto rad = element(all.get(), "radius", H5T_FLOAT);
      if (!rad) fail("/particles/all/radius disappeared (did the file change while modmd was reading it?)");
      expect_record(*rad, {n});
      out.radius.resize(n_);
      read_record(*rad, index_for(*rad), H5T_NATIVE_DOUBLE, out.radius.data());
      for (double r : out.radius)
        if (!std::isfinite(r) || r < 0) fail(fmt::format("{} holds a radius {} (radii must be finite and >= 0)", rad->path, r));
    }
    if (auto id = element(all.get(), "id", H5T_INTEGER)) {
      expect_record(*id, {n});
      out.id.resize(n_);
      read_record(*id, index_for(*id), H5T_NATIVE_INT64, out.id.data());
    }
    if (auto img = element(all.get(), "image", H5T_INTEGER)) {
      expect_record(*img, {n, d});
      out.image.resize(n_ * d);
      read_record(*img, index_for(*img), H5T_NATIVE_INT32, out.image.data());
    }
    if (auto edges = element(box.get(), "edges", H5T_FLOAT, "/particles/all/box/edges")) {
      const auto rec = record(*edges);
      const bool vec = rec.size() == 1 && rec[0] == d;
      const bool mat = rec.size() == 2 && rec[0] == d && rec[1] == d;
      if (!vec && !mat)
        fail(fmt::format("{} has records of shape {}; expected [{}] (or [{}, {}])", edges->path, shape_text(rec), dim_,
                         dim_, dim_));
      std::vector<double> e(vec ? d : d * d);
      read_record(*edges, index_for(*edges), H5T_NATIVE_DOUBLE, e.data());
      std::vector<double> L(d);
      for (hsize_t r = 0; r < d; ++r) {
        if (mat)
          for (hsize_t k = 0; k < d; ++k)
            if (k != r && e[r * d + k] != 0.0)
              fail(fmt::format("the box is not orthorhombic ({} has the off-diagonal entry {} = {}); modmd boxes "
                               "are orthorhombic",
                               edges->path, shape_text({r, k}), e[r * d + k]));
        L[r] = mat ? e[r * d + r] : e[r];
        if (!(L[r] > 0) || !std::isfinite(L[r]))
          fail(fmt::format("{}: the box length along {} must be positive, found {}", edges->path,
                           axis(static_cast<int>(r)), L[r]));
      }
      out.edges = std::move(L);
    }
    out.periodic = periodic_;
    return out;
  }

 private:
  struct Element {
    Hid value;                    // the dataset with the data
    bool series = false;          // time-dependent: value has a leading frame dimension
    std::vector<hsize_t> dims;    // of value
    Hid step;                     // step dataset of a series (may be absent)
    std::string path;             // for messages
    std::string step_path;
  };

  [[noreturn]] void fail(const std::string& msg) const {
    throw ParamError("path", fmt::format("{}: {}", file_, msg));
  }

  Hid open() const {
    check_readable_file(file_);
    const htri_t is = H5Fis_hdf5(file_.c_str());
    if (is < 0) cannot_open(file_, errno ? errno : EIO);
    if (is == 0) fail("not an HDF5 file (H5MD files are HDF5; for extended XYZ set format = \"extxyz\")");
    Hid f(H5Fopen(file_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!f.ok()) fail("HDF5 cannot open the file (is another program writing it?)");
    return f;
  }

  // Does the (relative) path exist below loc? Checks link by link, as H5Lexists requires.
  static bool exists(hid_t loc, const std::string& path) {
    std::size_t b = 0;
    for (;;) {
      const std::size_t e = path.find('/', b);
      const std::string part = path.substr(0, e);
      if (H5Lexists(loc, part.c_str(), H5P_DEFAULT) <= 0) return false;
      if (e == std::string::npos) return true;
      b = e + 1;
    }
  }

  Hid group(hid_t loc, const std::string& path, std::string shown_path = {}) const {
    if (shown_path.empty()) shown_path = "/" + path;
    if (!exists(loc, path)) fail(fmt::format("has no {} group (not an H5MD file written by modmd?)", shown_path));
    Hid g(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), H5Gclose);
    if (!g.ok()) fail(fmt::format("{} is not a group", shown_path));
    return g;
  }

  // The element `name` of group g, its value of type class `type` (H5T_FLOAT or H5T_INTEGER:
  // HDF5 would convert integer positions or truncate floating-point steps without a word).
  std::optional<Element> element(hid_t g, const std::string& name, H5T_class_t data_type,
                                 std::string shown_path = {}) const {
    if (shown_path.empty()) shown_path = "/particles/all/" + name;
    if (!exists(g, name)) return std::nullopt;
    const Hid obj(H5Oopen(g, name.c_str(), H5P_DEFAULT), H5Oclose);
    if (!obj.ok()) fail(fmt::format("cannot open {}", shown_path));
    Element e;
    const H5I_type_t type = H5Iget_type(obj.get());
    if (type == H5I_DATASET) {
      e.value = Hid(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
      e.path = shown_path;
    } else if (type == H5I_GROUP) {
      if (!exists(obj.get(), "value")) fail(fmt::format("{} is a group without a 'value' dataset", shown_path));
      e.value = Hid(H5Dopen2(obj.get(), "value", H5P_DEFAULT), H5Dclose);
      e.series = true;
      e.path = shown_path + "/value";
      e.step_path = shown_path + "/step";
      if (exists(obj.get(), "step")) {
        e.step = Hid(H5Dopen2(obj.get(), "step", H5P_DEFAULT), H5Dclose);
        if (!e.step.ok()) fail(fmt::format("cannot open {} (a dataset of integers)", e.step_path));
        expect_type(e.step.get(), H5T_INTEGER, e.step_path);
      }
    } else {
      fail(fmt::format("{} is neither a dataset nor a group", shown_path));
    }
    if (!e.value.ok()) fail(fmt::format("cannot open {}", e.path));
    expect_type(e.value.get(), data_type, e.path);
    const Hid sp(H5Dget_space(e.value.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(sp.get());
    if (rank < 0 || (e.series && rank < 1)) fail(fmt::format("cannot read the shape of {}", e.path));
    e.dims.resize(static_cast<std::size_t>(rank));
    H5Sget_simple_extent_dims(sp.get(), e.dims.data(), nullptr);
    return e;
  }

  static const char* class_name(H5T_class_t c) {
    switch (c) {
      case H5T_INTEGER: return "integers";
      case H5T_FLOAT: return "floating-point numbers";
      case H5T_STRING: return "strings";
      default: return "data that is neither integer nor floating-point";
    }
  }
  void expect_type(hid_t dataset, H5T_class_t want, const std::string& path) const {
    const Hid t(H5Dget_type(dataset), H5Tclose);
    const H5T_class_t got = t.ok() ? H5Tget_class(t.get()) : H5T_NO_CLASS;
    if (got != want) fail(fmt::format("{} holds {}; expected {}", path, class_name(got), class_name(want)));
  }

  static std::vector<hsize_t> record(const Element& e) {
    return e.series ? std::vector<hsize_t>(e.dims.begin() + 1, e.dims.end()) : e.dims;
  }
  static hsize_t frames(const Element& e) { return e.series ? e.dims[0] : 1; }

  void expect_record(const Element& e, const std::vector<hsize_t>& want) const {
    const auto rec = record(e);
    if (rec != want)
      fail(fmt::format("{} has records of shape {}; expected {} (N = {} particles, as in the positions)", e.path,
                       shape_text(rec), shape_text(want), n_));
  }

  // The steps of a series: explicit (a 1-D step dataset) or a fixed interval (a scalar step
  // dataset with an optional offset attribute). Empty: unknown.
  std::vector<std::int64_t> steps_of(const Element& e) const {
    std::vector<std::int64_t> s;
    if (!e.series || !e.step.ok()) return s;
    const Hid sp(H5Dget_space(e.step.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(sp.get());
    const hsize_t nf = frames(e);
    if (rank == 1) {
      hsize_t len = 0;
      H5Sget_simple_extent_dims(sp.get(), &len, nullptr);
      if (len != nf)
        fail(fmt::format("{} has {} entries but {} has {} frames; a time series has one step per frame",
                         e.step_path, len, e.path, nf));
      s.resize(static_cast<std::size_t>(len));
      if (len > 0 && H5Dread(e.step.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()) < 0)
        fail(fmt::format("cannot read the steps of {}", e.path));
    } else if (rank == 0) {
      std::int64_t every = 0, offset = 0;
      if (H5Dread(e.step.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &every) < 0)
        fail(fmt::format("cannot read the step of {}", e.path));
      if (H5Aexists(e.step.get(), "offset") > 0) {
        const Hid a(H5Aopen(e.step.get(), "offset", H5P_DEFAULT), H5Aclose);
        const Hid asp(H5Aget_space(a.get()), H5Sclose);
        const Hid at(H5Aget_type(a.get()), H5Tclose);
        if (H5Sget_simple_extent_npoints(asp.get()) != 1 || H5Tget_class(at.get()) != H5T_INTEGER ||
            H5Aread(a.get(), H5T_NATIVE_INT64, &offset) < 0)
          fail(fmt::format("cannot read the offset attribute of the step of {} (expected one integer)", e.path));
      }
      for (hsize_t i = 0; i < nf; ++i) {
        std::int64_t st = 0;
        if (__builtin_mul_overflow(static_cast<std::int64_t>(i), every, &st) || __builtin_add_overflow(st, offset, &st))
          fail(fmt::format("the steps of {} (offset {} + i * {}) overflow", e.path, offset, every));
        s.push_back(st);
      }
    } else {
      fail(fmt::format("{} has rank {}; expected a scalar (the step interval) or one entry per frame", e.step_path,
                       rank));
    }
    return s;
  }

  // The record of e that belongs to the chosen position frame: the one with the same step, or
  // the same index when the steps are not known.
  hsize_t index_for(const Element& e) const {
    if (!e.series) return 0;
    const auto steps = steps_of(e);
    if (step_ && !steps.empty()) {
      const auto it = std::find(steps.begin(), steps.end(), *step_);
      if (it == steps.end())
        throw ParamError("frame", fmt::format("{}: {} has no record at step {} (the step of position frame {}); "
                                              "choose a frame where both were written",
                                              file_, e.path, *step_, frame_));
      return static_cast<hsize_t>(it - steps.begin());
    }
    if (frame_ >= frames(e))
      throw ParamError("frame", fmt::format("{}: {} has only {} records, fewer than the positions", file_, e.path,
                                            frames(e)));
    return frame_;
  }

  void read_record(const Element& e, hsize_t index, hid_t memtype, void* buf) const {
    hsize_t count_all = 1;
    for (std::size_t k = e.series ? 1 : 0; k < e.dims.size(); ++k) count_all *= e.dims[k];
    if (count_all == 0) return;
    herr_t r;
    if (!e.series) {
      r = H5Dread(e.value.get(), memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
    } else {
      const Hid fsp(H5Dget_space(e.value.get()), H5Sclose);
      std::vector<hsize_t> start(e.dims.size(), 0), count = e.dims;
      start[0] = index;
      count[0] = 1;
      H5Sselect_hyperslab(fsp.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
      const Hid msp(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr), H5Sclose);
      r = H5Dread(e.value.get(), memtype, msp.get(), fsp.get(), H5P_DEFAULT, buf);
    }
    if (r < 0) fail(fmt::format("cannot read record {} of {} (wrong data type?)", index, e.path));
  }

  // The boundary attribute of the box group: "periodic" or "none" per axis, as fixed-length or
  // variable-length strings.
  std::vector<bool> boundary(hid_t box) const {
    const char* where = "/particles/all/box boundary";
    if (H5Aexists(box, "boundary") <= 0) fail("/particles/all/box has no 'boundary' attribute");
    const Hid a(H5Aopen(box, "boundary", H5P_DEFAULT), H5Aclose);
    const Hid ft(H5Aget_type(a.get()), H5Tclose);
    const Hid sp(H5Aget_space(a.get()), H5Sclose);
    const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
    if (H5Tget_class(ft.get()) != H5T_STRING || n != dim_)
      fail(fmt::format("{} must be {} strings (\"periodic\" or \"none\")", where, dim_));
    std::vector<std::string> s;
    if (H5Tis_variable_str(ft.get()) > 0) {
      const Hid mt(H5Tcopy(H5T_C_S1), H5Tclose);
      H5Tset_size(mt.get(), H5T_VARIABLE);
      std::vector<char*> buf(static_cast<std::size_t>(n), nullptr);
      if (H5Aread(a.get(), mt.get(), buf.data()) < 0) fail(fmt::format("cannot read {}", where));
      for (char* p : buf) {
        s.emplace_back(p ? p : "");
        H5free_memory(p);
      }
    } else {
      const std::size_t size = H5Tget_size(ft.get());
      std::vector<char> buf(size * static_cast<std::size_t>(n) + 1, '\0');
      if (H5Aread(a.get(), ft.get(), buf.data()) < 0) fail(fmt::format("cannot read {}", where));
      for (std::size_t k = 0; k < static_cast<std::size_t>(n); ++k) {
        std::string v(&buf[k * size], size);
        v = v.substr(0, v.find('\0'));
        s.emplace_back(trim(v));
      }
    }
    std::vector<bool> per;
    for (const auto& b : s) {
      if (b == "periodic") per.push_back(true);
      else if (b == "none") per.push_back(false);
      else fail(fmt::format("{}: expected \"periodic\" or \"none\", found \"{}\"", where, shown(b)));
    }
    return per;
  }

  std::string file_;
  int dim_;
  std::size_t n_ = 0;
  hsize_t frame_ = 0;                 // index of the chosen position record
  std::optional<std::int64_t> step_;  // its step, when known
  bool has_radius_ = false;
  std::vector<bool> periodic_;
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
  if (lengths.size() == 2) place_in<2>(f, box_of<2>(lengths, periodic), wrap, reader);
  else place_in<3>(f, box_of<3>(lengths, periodic), wrap, reader);
}

std::unique_ptr<Reader> open_xyz(const std::string& file, int dim, std::int64_t frame) {
  return std::make_unique<XyzReader>(file, dim, frame);
}
std::unique_ptr<Reader> open_h5md(const std::string& file, int dim, std::int64_t frame) {
  return std::make_unique<H5mdReader>(file, dim, frame);
}

}  // namespace modmd::from_file
