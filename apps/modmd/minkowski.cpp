// modmd minkowski CONFIG --radii START:STOP:COUNT [--frame K] [-o out.csv]
// Exact Minkowski functionals of the union of balls (discs) on the particles of one frame of an
// extended XYZ or H5MD file, without running MD (plugins/analyzer/minkowski/union_geometry.hpp).
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <hdf5.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "union_geometry.hpp"

namespace modmd::app {
namespace {

struct Config {
  int dim = 3;
  std::vector<double> x;       // n * dim
  std::vector<double> radius;  // empty: points
  std::vector<double> L;       // empty: no box
  std::vector<bool> periodic;
};

struct MinkowskiArgs {
  std::string config, radii, output;
  int frame = -1;
  int dimension = 0;
  bool points = false;
} g_args;

[[noreturn]] void fail(const std::string& m) { throw std::runtime_error(m); }

// shortest representation that reads back to the same double
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string value_of(const std::string& line, const std::string& key) {
  // key=value or key="v a l u e" (case-insensitive key)
  std::string low = line;
  std::transform(low.begin(), low.end(), low.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::string k = key;
  std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::size_t p = 0;
  while ((p = low.find(k + "=", p)) != std::string::npos) {
    if (p == 0 || std::isspace(static_cast<unsigned char>(low[p - 1]))) break;
    ++p;
  }
  if (p == std::string::npos) return {};
  p += k.size() + 1;
  if (p < line.size() && line[p] == '"') {
    const auto e = line.find('"', p + 1);
    if (e == std::string::npos) fail(fmt::format("unterminated quote after {}=", key));
    return line.substr(p + 1, e - p - 1);
  }
  auto e = line.find_first_of(" \t", p);
  return line.substr(p, e == std::string::npos ? std::string::npos : e - p);
}

Config read_xyz(const std::string& path, int frame, int want_dim) {
  std::ifstream in(path);
  if (!in) fail("cannot open " + path);
  std::vector<std::streampos> starts;
  std::string line;
  long ln = 0;
  // index the frames
  for (;;) {
    const std::streampos pos = in.tellg();
    if (!std::getline(in, line)) break;
    ++ln;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    long n = 0;
    try {
      n = std::stol(line);
    } catch (...) {
      fail(fmt::format("{}:{}: expected the atom count of a frame, found '{}'", path, ln, line));
    }
    starts.push_back(pos);
    for (long i = 0; i < n + 1; ++i)
      if (!std::getline(in, line)) fail(fmt::format("{}: frame {} is truncated", path, starts.size() - 1));
    ln += n + 1;
  }
  if (starts.empty()) fail(path + ": no frames");
  const long nf = static_cast<long>(starts.size());
  const long k = frame < 0 ? nf + frame : frame;
  if (k < 0 || k >= nf) fail(fmt::format("{} has {} frames; --frame {} is out of range", path, nf, frame));
  in.clear();
  in.seekg(starts[static_cast<std::size_t>(k)]);
  std::getline(in, line);
  const long n = std::stol(line);
  std::string header;
  std::getline(in, header);
  // Properties: name:type:count triples
  std::string props = value_of(header, "Properties");
  if (props.empty()) props = "species:S:1:pos:R:3";
  std::vector<std::string> parts;
  {
    std::stringstream ss(props);
    std::string t;
    while (std::getline(ss, t, ':')) parts.push_back(t);
  }
  if (parts.size() % 3) fail("Properties must be name:type:count triples, found '" + props + "'");
  int col = 0, pos_col = -1, pos_count = 0, rad_col = -1;
  for (std::size_t i = 0; i < parts.size(); i += 3) {
    const int c = std::stoi(parts[i + 2]);
    if (parts[i] == "pos") {
      pos_col = col;
      pos_count = c;
    }
    if (parts[i] == "radius") rad_col = col;
    col += c;
  }
  if (pos_col < 0) fail("Properties has no pos column: '" + props + "'");
  Config cfg;
  const std::string lat = value_of(header, "Lattice");
  std::vector<double> m;
  {
    std::stringstream ss(lat);
    double v;
    while (ss >> v) m.push_back(v);
  }
  cfg.dim = want_dim ? want_dim : (m.size() == 4 || pos_count == 2 ? 2 : 3);
  if (pos_count < cfg.dim) fail(fmt::format("pos has {} components, the analysis is {}D", pos_count, cfg.dim));
  if (!m.empty()) {
    const int md = m.size() == 9 ? 3 : m.size() == 4 ? 2 : 0;
    if (md == 0) fail("Lattice must have 9 (or 4 in 2D) numbers");
    for (int a = 0; a < md; ++a)
      for (int b = 0; b < md; ++b)
        if (a != b && m[static_cast<std::size_t>(a * md + b)] != 0) fail("the Lattice is not orthorhombic");
    for (int a = 0; a < cfg.dim; ++a) cfg.L.push_back(m[static_cast<std::size_t>(a * md + a)]);
    const std::string pbc = value_of(header, "pbc");
    std::stringstream ss(pbc);
    std::string t;
    while (ss >> t) cfg.periodic.push_back(t == "T" || t == "t" || t == "1" || t == "True" || t == "true");
    if (pbc.empty()) cfg.periodic.assign(static_cast<std::size_t>(cfg.dim), true);
    cfg.periodic.resize(static_cast<std::size_t>(cfg.dim), false);
  }
  for (long i = 0; i < n; ++i) {
    std::getline(in, line);
    std::stringstream ss(line);
    std::vector<std::string> tok;
    std::string t;
    while (ss >> t) tok.push_back(t);
    if (static_cast<int>(tok.size()) < col) fail(fmt::format("{}: atom {} of frame {} has {} columns, Properties lists {}", path, i, k, tok.size(), col));
    for (int a = 0; a < cfg.dim; ++a) cfg.x.push_back(std::stod(tok[static_cast<std::size_t>(pos_col + a)]));
    if (rad_col >= 0) cfg.radius.push_back(std::stod(tok[static_cast<std::size_t>(rad_col)]));
  }
  return cfg;
}

struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

// reads frame `frame` of a dataset [frames, ...] (or the whole dataset when it has rank `rank0`)
std::vector<double> read_frame(hid_t file, const std::string& path, int frame, int rank0, std::vector<hsize_t>& dims) {
  H5 d{H5Dopen2(file, path.c_str(), H5P_DEFAULT), H5Dclose};
  if (d.id < 0) fail("no dataset " + path);
  H5 s{H5Dget_space(d.id), H5Sclose};
  const int r = H5Sget_simple_extent_ndims(s.id);
  dims.assign(static_cast<std::size_t>(r), 0);
  H5Sget_simple_extent_dims(s.id, dims.data(), nullptr);
  if (r == rank0) {
    hsize_t tot = 1;
    for (hsize_t v : dims) tot *= v;
    std::vector<double> out(tot);
    H5Dread(d.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
    return out;
  }
  const long nf = static_cast<long>(dims[0]);
  const long k = frame < 0 ? nf + frame : frame;
  if (k < 0 || k >= nf) fail(fmt::format("{} has {} frames; --frame {} is out of range", path, nf, frame));
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = static_cast<hsize_t>(k);
  count[0] = 1;
  H5Sselect_hyperslab(s.id, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hsize_t tot = 1;
  for (std::size_t i = 1; i < dims.size(); ++i) tot *= dims[i];
  H5 ms{H5Screate_simple(1, &tot, nullptr), H5Sclose};
  std::vector<double> out(tot);
  if (H5Dread(d.id, H5T_NATIVE_DOUBLE, ms.id, s.id, H5P_DEFAULT, out.data()) < 0) fail("cannot read " + path);
  dims.erase(dims.begin());
  return out;
}

Config read_h5md(const std::string& path, int frame) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  H5 f{H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  if (f.id < 0) fail("cannot open " + path + " as HDF5");
  Config cfg;
  std::vector<hsize_t> dims;
  cfg.x = read_frame(f.id, "/particles/all/position/value", frame, 2, dims);
  if (dims.size() != 2) fail("unexpected shape of /particles/all/position/value");
  cfg.dim = static_cast<int>(dims[1]);
  if (H5Lexists(f.id, "/particles/all/radius", H5P_DEFAULT) > 0) {
    std::vector<hsize_t> rd;
    cfg.radius = read_frame(f.id, "/particles/all/radius/value", frame, 1, rd);
  }
  // box: edges (D x D matrix, or a time series of them)
  std::vector<hsize_t> bd;
  std::vector<double> e;
  if (H5Lexists(f.id, "/particles/all/box", H5P_DEFAULT) > 0 &&
      H5Lexists(f.id, "/particles/all/box/edges", H5P_DEFAULT) > 0) {
    const bool series = H5Lexists(f.id, "/particles/all/box/edges/value", H5P_DEFAULT) > 0;
    e = series ? read_frame(f.id, "/particles/all/box/edges/value", frame, 2, bd)
                                    : read_frame(f.id, "/particles/all/box/edges", frame, 2, bd);
    const std::size_t dd = static_cast<std::size_t>(cfg.dim);
    for (std::size_t a = 0; a < dd; ++a) cfg.L.push_back(e.size() == dd * dd ? e[a * dd + a] : e[a]);
    cfg.periodic.assign(dd, true);
    H5 box{H5Gopen2(f.id, "/particles/all/box", H5P_DEFAULT), H5Gclose};
    if (H5Aexists(box.id, "boundary") > 0) {
      H5 a{H5Aopen(box.id, "boundary", H5P_DEFAULT), H5Aclose};
      H5 t{H5Aget_type(a.id), H5Tclose};
      const std::size_t sz = H5Tget_size(t.id);
      std::vector<char> buf(sz * dd + 1, '\0');
      if (!H5Tis_variable_str(t.id) && H5Aread(a.id, t.id, buf.data()) >= 0)
        for (std::size_t k = 0; k < dd; ++k) cfg.periodic[k] = std::string(&buf[k * sz], strnlen(&buf[k * sz], sz)) == "periodic";
    }
  }
  return cfg;
}

}  // namespace

CLI::App* add_minkowski_command(CLI::App& app) {
  auto* c = app.add_subcommand("minkowski",
                               "exact Minkowski functionals of the union of balls on a configuration (XYZ or H5MD)");
  c->add_option("config", g_args.config, "extended XYZ (.xyz) or H5MD (.h5) file")->required();
  c->add_option("--radii", g_args.radii, "START:STOP:COUNT (STOP included)")->required();
  c->add_option("--frame", g_args.frame, "frame index (negative: from the end; default -1, the last)");
  c->add_option("-o,--output", g_args.output, "CSV output (default: standard output)");
  c->add_option("--dimension", g_args.dimension, "2 or 3 (default: from the file)");
  c->add_flag("--points", g_args.points, "ignore a radius column (balls of radius R on the centres)");
  return c;
}

int cmd_minkowski() {
  try {
    const auto& a = g_args;
    double r0 = 0, r1 = 0;
    long cnt = 0;
    {
      std::stringstream ss(a.radii);
      std::string p0, p1, p2;
      if (!std::getline(ss, p0, ':') || !std::getline(ss, p1, ':') || !std::getline(ss, p2) || p0.empty() || p1.empty())
        fail("--radii must be START:STOP:COUNT, found '" + a.radii + "'");
      r0 = std::stod(p0);
      r1 = std::stod(p1);
      cnt = std::stol(p2);
      if (cnt < 1 || !(r1 >= r0) || !(r0 >= 0)) fail("--radii: need 0 <= START <= STOP and COUNT >= 1");
    }
    std::vector<double> radii;
    for (long i = 0; i < cnt; ++i) radii.push_back(cnt == 1 ? r0 : r0 + (r1 - r0) * static_cast<double>(i) / static_cast<double>(cnt - 1));
    if (cnt > 1) radii.back() = r1;  // STOP included exactly
    const bool h5 = a.config.size() > 3 && (a.config.ends_with(".h5") || a.config.ends_with(".h5md") || a.config.ends_with(".hdf5"));
    Config cfg = h5 ? read_h5md(a.config, a.frame) : read_xyz(a.config, a.frame, a.dimension);
    if (a.dimension && a.dimension != cfg.dim) fail(fmt::format("the file is {}D", cfg.dim));
    if (cfg.dim != 2 && cfg.dim != 3) fail("only 2D and 3D");
    const std::size_t D = static_cast<std::size_t>(cfg.dim), n = cfg.x.size() / D;
    double add = 0;
    bool unequal = false;
    if (!cfg.radius.empty() && !a.points) {
      add = cfg.radius[0];
      for (double r : cfg.radius)
        if (std::fabs(r - add) > 1e-12 * std::max(1.0, add)) unequal = true;
      if (unequal) add = 0;
    }
    std::vector<double> rr = radii;
    for (double& r : rr) r += add;
    if (cfg.L.empty()) {
      cfg.L.assign(D, 1.0);
      cfg.periodic.assign(D, false);
    }
    std::ostringstream out;
    if (D == 3) {
      std::vector<std::array<double, 3>> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = {cfg.x[3 * i], cfg.x[3 * i + 1], cfg.x[3 * i + 2]};
      const std::array<double, 3> L3{cfg.L[0], cfg.L[1], cfg.L[2]};
      const std::array<bool, 3> p3{cfg.periodic[0], cfg.periodic[1], cfg.periodic[2]};
      const auto f = unequal ? minkowski::union_of_balls_radii(x, cfg.radius, L3, p3, rr)
                             : minkowski::union_of_balls(x, L3, p3, rr);
      out << "radius,volume,area,mean_curvature,euler,phi0,phi1,phi2,phi3\n";
      for (std::size_t r = 0; r < rr.size(); ++r) {
        const double m[4] = {f[r].volume, f[r].area, f[r].mean_curvature, f[r].euler};
        out << num(radii[r]);
        for (double v : m) out << ',' << num(v);
        for (int nu = 0; nu < 4; ++nu) {
          double m1 = minkowski::mnu_ball(nu, rr[r]);
          if (unequal) {  // mean single-grain value
            m1 = 0;
            for (double pr : cfg.radius) m1 += minkowski::mnu_ball(nu, pr + rr[r]) / static_cast<double>(n);
          }
          out << ',' << num(m1 > 0 && n ? m[nu] / (static_cast<double>(n) * m1) : NAN);
        }
        out << '\n';
      }
    } else {
      std::vector<std::array<double, 2>> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = {cfg.x[2 * i], cfg.x[2 * i + 1]};
      const std::array<double, 2> L2{cfg.L[0], cfg.L[1]};
      const std::array<bool, 2> p2{cfg.periodic[0], cfg.periodic[1]};
      const auto f = unequal ? minkowski::union_of_discs_radii(x, cfg.radius, L2, p2, rr)
                             : minkowski::union_of_discs(x, L2, p2, rr);
      out << "radius,area,perimeter,euler,phi0,phi1,phi2\n";
      for (std::size_t r = 0; r < rr.size(); ++r) {
        const double m[3] = {f[r].area, f[r].perimeter, f[r].euler};
        out << num(radii[r]);
        for (double v : m) out << ',' << num(v);
        for (int nu = 0; nu < 3; ++nu) {
          double m1 = minkowski::mnu_disc(nu, rr[r]);
          if (unequal) {  // mean single-grain value
            m1 = 0;
            for (double pr : cfg.radius) m1 += minkowski::mnu_disc(nu, pr + rr[r]) / static_cast<double>(n);
          }
          out << ',' << num(m1 > 0 && n ? m[nu] / (static_cast<double>(n) * m1) : NAN);
        }
        out << '\n';
      }
    }
    if (a.output.empty()) {
      std::cout << out.str();
    } else {
      std::ofstream o(a.output);
      if (!(o << out.str())) fail("cannot write " + a.output);
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "modmd minkowski: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace modmd::app
