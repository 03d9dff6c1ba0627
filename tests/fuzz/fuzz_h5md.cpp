// Fuzz harness: the H5MD reader of the from-file initializer. Fuzzing the bytes of an HDF5 file
// would mostly fuzz libhdf5's own parser; this harness fuzzes the reader's logic instead. The
// input describes an H5MD-like file (which groups and attributes exist, and for every element
// of /particles/all whether it is absent, a plain dataset or a time series, its data type, shape,
// step dataset and values); the harness writes that file with the HDF5 library and reads it as
// a 2D or 3D scene would, and places the frame into its box (placement.hpp). Only ParamError
// (the reader's diagnostics) may leave the reader.
//
// Input layout (a byte past the end reads as 0):
//   flags: bit 0 scene dimension 3 (else 2); bits 1-2 frame (-1, 0, 1, -2); bit 3 no
//          /particles/all; bit 4 no box group; bit 5 no dimension attribute; bit 6 dimension
//          attribute with 2 entries; bit 7 dimension attribute as a string
//   dimension value (% 5); boundary: mode (% 4: absent, fixed-length, variable-length strings,
//          integers), count (% 4), one byte per entry (% 3: "periodic", "none", "bogus")
//   then for position, velocity, radius, id, image, box/edges: see element() below.
#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <modmd/error.hpp>
#include <string>
#include <vector>

#include "harness.hpp"
#include "placement.hpp"
#include "readers.hpp"

namespace {

struct Bytes {
  const std::uint8_t* p;
  std::size_t n, i = 0;
  std::uint8_t u8() { return i < n ? p[i++] : 0; }
  double number() {
    static const double table[] = {0.0, 1.0, -1.0, 0.5, 2.0, 10.0, 3.0, 1e-300, 1e300, -0.0,
                                   std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                   -std::numeric_limits<double>::infinity(), 7.25, 100.0, -5.0};
    const std::uint8_t b = u8();
    return (b & 0x80) ? static_cast<double>(b & 0x7f) - 64.0 : table[b & 15];
  }
};

// A step number: small (-64 ... 63) or one of the extremes.
std::int64_t step_value(std::uint8_t b) {
  static const std::int64_t big[] = {std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min(),
                                     std::int64_t{1} << 62, -(std::int64_t{1} << 62)};
  return (b & 0x80) ? big[b & 3] : static_cast<std::int64_t>(b & 0x7f) - 64;
}

void put_attr_strings(hid_t loc, const char* name, const std::vector<std::string>& v, bool variable) {
  const hsize_t n = v.size();
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t t = H5Tcopy(H5T_C_S1);
  if (variable) {
    H5Tset_size(t, H5T_VARIABLE);
    std::vector<const char*> ptr;
    for (const auto& s : v) ptr.push_back(s.c_str());
    const hid_t a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, ptr.data());
    H5Aclose(a);
  } else {
    const std::size_t len = 9;
    H5Tset_size(t, len);
    std::vector<char> buf(len * v.size() + 1, '\0');
    for (std::size_t k = 0; k < v.size(); ++k) std::strncpy(&buf[k * len], v[k].c_str(), len);
    const hid_t a = H5Acreate2(loc, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, buf.data());
    H5Aclose(a);
  }
  H5Tclose(t);
  H5Sclose(sp);
}

// A dataset `name` under loc: type (% 4: double, int64, int32, fixed string), rank (% 4), the
// extents (% 5 each), then one byte per value.
void dataset(hid_t loc, const char* name, Bytes& in) {
  const int type = in.u8() % 4;
  const int rank = in.u8() % 4;
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  hsize_t count = 1;
  for (auto& d : dims) count *= (d = in.u8() % 5);
  const hid_t sp = rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(rank, dims.data(), nullptr);
  hid_t ft = type == 0 ? H5Tcopy(H5T_NATIVE_DOUBLE) : type == 1 ? H5Tcopy(H5T_NATIVE_INT64)
             : type == 2 ? H5Tcopy(H5T_NATIVE_INT32) : H5Tcopy(H5T_C_S1);
  if (type == 3) H5Tset_size(ft, 4);
  const hid_t ds = H5Dcreate2(loc, name, ft, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (ds >= 0 && count > 0) {
    if (type == 0) {
      std::vector<double> v(count);
      for (auto& x : v) x = in.number();
      H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    } else if (type == 1 || type == 2) {
      std::vector<std::int64_t> v(count);
      for (auto& x : v) x = static_cast<std::int8_t>(in.u8());
      H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    } else {
      std::vector<char> v(4 * count, 'a');
      H5Dwrite(ds, ft, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    }
  }
  if (ds >= 0) H5Dclose(ds);
  H5Tclose(ft);
  H5Sclose(sp);
}

// One element: mode (% 5: absent, plain dataset, group with value and step, group without
// value, group whose 'value' is a group), then the value dataset; for mode 2 the step: mode
// (% 4: absent, scalar every [+ offset attribute], a 1-D list, a 1-D list of doubles).
void element(hid_t loc, const char* name, Bytes& in) {
  const int mode = in.u8() % 5;
  if (mode == 0) return;
  if (mode == 1) return dataset(loc, name, in);
  const hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) return;
  if (mode == 2) {
    dataset(g, "value", in);
    const int smode = in.u8() % 4;
    if (smode == 1) {
      const hid_t sp = H5Screate(H5S_SCALAR);
      const hid_t ds = H5Dcreate2(g, "step", H5T_NATIVE_INT64, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      const std::int64_t every = step_value(in.u8());
      H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &every);
      if (const std::uint8_t oflags = in.u8(); oflags & 1) {  // the offset attribute: 1 value, or (oflags >> 1) % 4
        const hsize_t count = (oflags >> 1) % 4;                  // values in a 1-D attribute (0: a scalar)
        std::int64_t offset[3];
        for (auto& o : offset) o = step_value(in.u8());
        const hid_t asp = count == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr);
        const hid_t a = H5Acreate2(ds, "offset", H5T_NATIVE_INT64, asp, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_INT64, offset);
        H5Aclose(a);
        H5Sclose(asp);
      }
      H5Dclose(ds);
      H5Sclose(sp);
    } else if (smode >= 2) {
      const hsize_t len = in.u8() % 6;
      const hid_t sp = H5Screate_simple(1, &len, nullptr);
      const hid_t t = smode == 2 ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
      const hid_t ds = H5Dcreate2(g, "step", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      std::vector<std::int64_t> v(len);
      for (auto& x : v) x = static_cast<std::int8_t>(in.u8());
      if (len > 0) H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
      H5Dclose(ds);
      H5Sclose(sp);
    }
  } else if (mode == 4) {
    const hid_t v = H5Gcreate2(g, "value", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (v >= 0) H5Gclose(v);
  }
  H5Gclose(g);
}

bool write_file(const std::string& file, Bytes& in, int& dim, std::int64_t& frame) {
  const std::uint8_t flags = in.u8();
  dim = (flags & 1) ? 3 : 2;
  static const std::int64_t frames[] = {-1, 0, 1, -2};
  frame = frames[(flags >> 1) & 3];
  const hid_t f = H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) return false;
  const std::uint8_t dimension = in.u8() % 5;
  const std::uint8_t bmode = in.u8() % 4, bcount = in.u8() % 4;
  std::vector<std::string> boundary;
  for (int k = 0; k < bcount; ++k) {
    static const char* names[] = {"periodic", "none", "bogus "};
    boundary.push_back(names[in.u8() % 3]);
  }
  if (!(flags & 8)) {
    const hid_t p = H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t all = H5Gcreate2(p, "all", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    hid_t box = -1;
    if (!(flags & 16)) {
      box = H5Gcreate2(all, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      if (!(flags & 32)) {
        if (flags & 128) {
          put_attr_strings(box, "dimension", {std::to_string(dimension)}, false);
        } else {
          const hsize_t n = (flags & 64) ? 2 : 1;
          const int v[2] = {dimension, dimension};
          const hid_t sp = H5Screate_simple(1, &n, nullptr);
          const hid_t a = H5Acreate2(box, "dimension", H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT);
          H5Awrite(a, H5T_NATIVE_INT, v);
          H5Aclose(a);
          H5Sclose(sp);
        }
      }
      if (bmode == 1 || bmode == 2) {
        put_attr_strings(box, "boundary", boundary, bmode == 2);
      } else if (bmode == 3) {
        const hsize_t n = bcount;
        std::vector<int> v(bcount, 1);
        const hid_t sp = H5Screate_simple(1, &n, nullptr);
        const hid_t a = H5Acreate2(box, "boundary", H5T_NATIVE_INT32, sp, H5P_DEFAULT, H5P_DEFAULT);
        if (n > 0) H5Awrite(a, H5T_NATIVE_INT, v.data());
        H5Aclose(a);
        H5Sclose(sp);
      }
    }
    for (const char* name : {"position", "velocity", "radius", "id", "image"}) element(all, name, in);
    if (box >= 0) {
      element(box, "edges", in);
      H5Gclose(box);
    }
    H5Gclose(all);
    H5Gclose(p);
  }
  H5Fclose(f);
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the harness's own writes may fail by design
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string file = modmd::fuzz::scratch_file(".h5");
  Bytes in{data, size};
  int dim = 3;
  std::int64_t frame = -1;
  if (!write_file(file, in, dim, frame)) return 0;
  try {
    auto r = modmd::from_file::open_h5md(file, dim, frame);
    const bool radius = r->has_radius();
    const auto f = r->read();
    const auto d = static_cast<std::size_t>(dim);
    if (f.x.size() != f.n * d || (!f.v.empty() && f.v.size() != f.x.size()) ||
        (!f.radius.empty() && f.radius.size() != f.n) || (radius && f.radius.size() != f.n) ||
        (!f.id.empty() && f.id.size() != f.n) || (!f.image.empty() && f.image.size() != f.x.size()) ||
        (f.edges && f.edges->size() != d) || f.periodic.size() != d) {
      std::fprintf(stderr, "modmd fuzz (h5md): inconsistent frame data\n");
      std::abort();
    }
    // As the extended-XYZ reader guarantees: finite positions and velocities, radii >= 0.
    for (const auto* a : {&f.x, &f.v})
      for (double x : *a)
        if (!std::isfinite(x)) {
          std::fprintf(stderr, "modmd fuzz (h5md): a non-finite position or velocity passed the reader\n");
          std::abort();
        }
    for (double r : f.radius)
      if (!(r >= 0) || !std::isfinite(r)) {
        std::fprintf(stderr, "modmd fuzz (h5md): a radius %g passed the reader\n", r);
        std::abort();
      }
    modmd::fuzz::check_placement(f, dim, *r);
  } catch (const modmd::ParamError&) {
  } catch (const std::exception& e) {
    modmd::fuzz::unexpected_exception("h5md", &e);
  } catch (...) {
    modmd::fuzz::unexpected_exception("h5md", nullptr);
  }
  return 0;
}
