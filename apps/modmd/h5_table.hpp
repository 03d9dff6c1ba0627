#pragma once
// The command-line tools' HDF5 tables (sweep, isotherms): written under NAME.tmp and renamed to
// NAME once closed without error, so that a killed or failed run leaves no half-written table
// under the final name (the csv tables are written the same way); and their 1-D double columns.
#include <fmt/format.h>
#include <hdf5.h>

#include <filesystem>
#include <string>
#include <vector>

#include <modmd/error.hpp>

namespace modmd::app {

class H5Table {
 public:
  explicit H5Table(std::string file) : file_(std::move(file)), tmp_(file_ + ".tmp") {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    id_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (id_ < 0) throw RunError(fmt::format("{}: cannot create the table", tmp_));
  }
  H5Table(const H5Table&) = delete;
  H5Table& operator=(const H5Table&) = delete;
  // Not committed (an exception on the way): the temporary goes.
  ~H5Table() {
    if (id_ < 0) return;
    H5Fclose(id_);
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
  hid_t id() const { return id_; }
  // Closes the file and moves it into place.
  void commit() {
    const herr_t r = H5Fclose(id_);
    id_ = -1;
    if (r < 0) {
      std::error_code ec;
      std::filesystem::remove(tmp_, ec);
      throw RunError(fmt::format("{}: HDF5 error while writing the table", tmp_));
    }
    std::filesystem::rename(tmp_, file_);
  }

 private:
  std::string file_, tmp_;
  hid_t id_ = -1;
};

// A 1-D dataset of doubles named `name` in group g.
inline void write_doubles(hid_t g, const std::string& name, const std::vector<double>& v) {
  const hsize_t n = v.size();
  const hid_t sp = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(g, name.c_str(), H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (n) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(sp);
}

}  // namespace modmd::app
