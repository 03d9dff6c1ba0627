// The journaled HDF5 driver of the output file (core/src/journal_vfd.cpp).
// Reference: a model of the dataset's values kept in memory, and HDF5's own default driver
// (sec2) reading the file the journaled driver wrote.
#include <doctest/doctest.h>
#include <hdf5.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "../../core/src/journal_vfd.hpp"

namespace fs = std::filesystem;
using modmd::journal::fapl;
using modmd::journal::journal_path;

namespace {

constexpr hsize_t kN = 4096, kChunk = 64;

std::vector<double> read_all(hid_t file, const char* name) {
  std::vector<double> v(kN);
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  REQUIRE(d >= 0);
  REQUIRE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  H5Dclose(d);
  return v;
}

// What the default driver reads from the file on disk.
std::vector<double> read_with_sec2(const fs::path& p, const char* name) {
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  auto v = read_all(f, name);
  H5Fclose(f);
  return v;
}

void write_range(hid_t d, hsize_t lo, hsize_t hi, const std::vector<double>& model) {
  const hid_t fs_ = H5Dget_space(d);
  const hsize_t count = hi - lo;
  H5Sselect_hyperslab(fs_, H5S_SELECT_SET, &lo, nullptr, &count, nullptr);
  const hid_t ms = H5Screate_simple(1, &count, nullptr);
  REQUIRE(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs_, H5P_DEFAULT, model.data() + lo) >= 0);
  H5Sclose(ms);
  H5Sclose(fs_);
}

}  // namespace

TEST_CASE("journaled driver: reads see the writes, every flush leaves the file the default driver reads") {
  const fs::path p = fs::temp_directory_path() / "modmd_test_journal.h5";
  fs::remove(p);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t fa = fapl();
  H5Pset_sieve_buf_size(fa, 0);  // every raw read and write through the driver
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fa);
  H5Pclose(fa);
  REQUIRE(f >= 0);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &kChunk);
  const double zero = 0;
  H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &zero);
  const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
  H5Pset_chunk_cache(dapl, 0, 0, 1.0);  // no chunk cache: partial chunk writes read the driver
  const hid_t space = H5Screate_simple(1, &kN, nullptr);
  const hid_t d = H5Dcreate2(f, "a", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, dapl);
  REQUIRE(d >= 0);
  REQUIRE(H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0);  // (as the output writer does after creating the file)

  std::vector<double> model(kN, 0.0), committed = model;
  std::mt19937_64 rng(7);
  int flushes = 0, journaled = 0, extra = 0;
  for (int op = 0; op < 600; ++op) {
    const hsize_t lo = rng() % kN, len = 1 + rng() % 200, hi = std::min(kN, lo + len);
    for (hsize_t i = lo; i < hi; ++i) model[i] = static_cast<double>(rng() % 1000000) + 0.25;
    write_range(d, lo, hi, model);
    if (op % 7 == 0) {  // reads through the driver: the held bytes over the committed file
      CHECK(read_all(f, "a") == model);
    }
    if (op % 40 == 39) {  // a second dataset that comes and goes (frees space, may shrink the file)
      const std::string name = "extra" + std::to_string(extra++);
      const hid_t e = H5Dcreate2(f, name.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, dapl);
      write_range(e, 0, kN, model);
      H5Dclose(e);
      if (extra % 2 == 0) REQUIRE(H5Ldelete(f, name.c_str(), H5P_DEFAULT) >= 0);
    }
    if (op % 25 == 24) {
      // the file on disk is the last flush's until the next one completes
      CHECK(read_with_sec2(p, "a") == committed);
      REQUIRE(H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0);
      committed = model;
      ++flushes;
      CHECK(read_with_sec2(p, "a") == committed);
      if (fs::exists(journal_path(p))) {  // (a flush with only new bytes past the old end needs none)
        ++journaled;
        CHECK(fs::file_size(journal_path(p)) == 0);  // emptied after every flush
      }
    }
  }
  CHECK(flushes == 24);
  CHECK(journaled >= 20);
  H5Dclose(d);
  H5Sclose(space);
  H5Pclose(dapl);
  H5Pclose(dcpl);
  REQUIRE(H5Fclose(f) >= 0);
  CHECK_FALSE(fs::exists(journal_path(p)));  // a closed file leaves no journal
  CHECK(read_with_sec2(p, "a") == model);
  // reopened through the driver (read-write) and read back
  const hid_t fa2 = fapl();
  const hid_t g = H5Fopen(p.c_str(), H5F_ACC_RDWR, fa2);
  H5Pclose(fa2);
  REQUIRE(g >= 0);
  CHECK(read_all(g, "a") == model);
  CHECK(read_all(g, "extra0") == read_with_sec2(p, "extra0"));
  H5Fclose(g);
  fs::remove(p);
}

TEST_CASE("journaled driver: recover() leaves a file without a journal alone, drops an incomplete one") {
  const fs::path p = fs::temp_directory_path() / "modmd_test_journal2.h5";
  {
    const hid_t fa = fapl();
    const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fa);
    H5Pclose(fa);
    REQUIRE(f >= 0);
    H5Fclose(f);
  }
  const auto size = fs::file_size(p);
  CHECK_FALSE(modmd::journal::recover(p));
  {  // a journal cut short by a kill: not applied, removed
    std::FILE* j = std::fopen(journal_path(p).c_str(), "wb");
    std::fputs("MODMDJ01 cut short", j);
    std::fclose(j);
  }
  CHECK_FALSE(modmd::journal::recover(p));
  CHECK_FALSE(fs::exists(journal_path(p)));
  CHECK(fs::file_size(p) == size);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(f >= 0);
  if (f >= 0) H5Fclose(f);
  fs::remove(p);
}

// ---- a process killed inside a flush ----
// A child process (this test binary again, with a filter) writes a dataset, flushing after each
// of 6 steps; the driver's test hook (MODMD_TEST_KILL_IN_FLUSH) kills it in its 3rd journaled
// flush. Step 1 allocates the chunks (new bytes past the end); steps 2 - 6 overwrite them in
// place, and with them the metadata: what only the journal can make whole.
namespace {
std::vector<double> after_step(int step) {
  std::vector<double> v(kN);
  for (hsize_t i = 0; i < kN; ++i) v[i] = 1000.0 * step + static_cast<double>(i);
  return v;
}
}  // namespace

TEST_CASE("journal child" * doctest::skip(std::getenv("MODMD_JOURNAL_CHILD") == nullptr)) {
  const fs::path p = std::getenv("MODMD_JOURNAL_CHILD");
  const hid_t fa = fapl();
  const hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fa);
  H5Pclose(fa);
  REQUIRE(f >= 0);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &kChunk);
  const hid_t space = H5Screate_simple(1, &kN, nullptr);
  const hid_t d = H5Dcreate2(f, "a", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  REQUIRE(H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0);
  for (int step = 1; step <= 6; ++step) {
    write_range(d, 0, kN, after_step(step));
    const std::string name = "s" + std::to_string(step);  // and a new object per step
    const hid_t g = H5Gcreate2(f, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    REQUIRE(H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0);
  }
  FAIL("the test hook did not kill this process");
}

TEST_CASE("journaled driver: a process killed inside a flush leaves a file that recover() completes") {
  for (const std::string point : {"journal", "applying", "applied"}) {
    CAPTURE(point);
    const fs::path p = fs::temp_directory_path() / ("modmd_test_journal_" + point + ".h5");
    fs::remove(p);
    const pid_t pid = ::fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      ::setenv("MODMD_TEST_KILL_IN_FLUSH", (point + ":3").c_str(), 1);
      ::setenv("MODMD_JOURNAL_CHILD", p.c_str(), 1);
      ::execl("/proc/self/exe", "test_journal", "--test-case=journal child", "--no-version", nullptr);
      ::_exit(127);
    }
    int status = 0;
    REQUIRE(::waitpid(pid, &status, 0) == pid);
    CHECK((WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL));
    REQUIRE(fs::exists(journal_path(p)));
    CHECK(fs::file_size(journal_path(p)) > 0);
    // an incomplete journal is dropped (the file is the 2nd step's); a complete one applied
    const bool applied = modmd::journal::recover(p);
    CHECK(applied == (point != "journal"));
    CHECK_FALSE(fs::exists(journal_path(p)));
    const int step = point == "journal" ? 2 : 3;
    CHECK(read_with_sec2(p, "a") == after_step(step));
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    REQUIRE(f >= 0);
    for (int s = 1; s <= 4; ++s)
      CHECK(H5Lexists(f, ("s" + std::to_string(s)).c_str(), H5P_DEFAULT) == (s <= step ? 1 : 0));
    H5Fclose(f);
    fs::remove(p);
  }
}
