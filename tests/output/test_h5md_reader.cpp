// The core's H5MD reader (core/src/h5md_reader.cpp) on files the core's writer writes: the
// groups and observables it lists, the series it reads back, the frame matched by step, and the
// errors for what is not there or not of the expected shape, each naming the file and dataset.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include <modmd/h5md.hpp>
#include <modmd/h5md_reader.hpp>

namespace fs = std::filesystem;
using modmd::H5mdFile;
using modmd::H5mdFrameReader;
using modmd::H5mdReadError;

namespace {

// A 2D output of 3 particles with two frames (steps 0 and 10), a scalar observable sampled at
// steps 0, 5, 10 and a vector observable; `complete` only when asked.
fs::path write_output(const std::string& name, bool complete) {
  const fs::path p = fs::temp_directory_path() / (name + "-" + std::to_string(getpid()) + ".h5");
  fs::remove(p);
  {
    modmd::H5mdWriter w(p, 2, "test", "", {true, false}, true, {4.0, 5.0});
    for (std::uint64_t s : {0u, 10u}) {
      const double shift = static_cast<double>(s) / 10.0;
      const std::vector<double> x{0.5 + shift, 1.0, 1.5, 2.0, 2.5, 3.0}, v{1, 2, 3, 4, 5, 6}, edges{4.0, 5.0};
      const std::vector<std::int64_t> id{7, 8, 9};
      modmd::H5mdWriter::Frame f{s, 0.1 * static_cast<double>(s), 3, x.data(), v.data()};
      f.id = id.data();
      f.box_edges = edges.data();
      w.write_frame(f);
    }
    for (std::uint64_t s : {0u, 5u, 10u}) w.scalar("energy", s, 0.1 * static_cast<double>(s), 1.0 + double(s), "");
    const std::vector<double> vec{1.0, 2.0};
    w.vector("profile", 0, 0.0, vec, "");
    if (complete) w.mark_complete();
  }
  return p;
}

bool mentions(const H5mdReadError& e, const std::string& what) { return std::string(e.what()).find(what) != std::string::npos; }

}  // namespace

TEST_CASE("observables: listed, scalar series read back, vectors refused as scalars") {
  const fs::path p = write_output("reader-obs", true);
  const H5mdFile f(p.string());
  const auto obs = f.observables();
  CHECK(obs == std::vector<std::string>{"energy", "profile"});
  CHECK(f.particle_groups() == std::vector<std::string>{"all"});
  const auto e = f.scalar_series("energy");
  REQUIRE(e);
  CHECK(*e == std::vector<double>{1.0, 6.0, 11.0});
  CHECK_FALSE(f.scalar_series("pressure"));
  try {
    (void)f.scalar_series("profile");
    FAIL("a vector observable read as a scalar series");
  } catch (const H5mdReadError& err) {
    CHECK(mentions(err, p.string()));
    CHECK(mentions(err, "/observables/profile/value"));
    CHECK(mentions(err, "[samples]"));
  }
  const auto prof = f.element("/observables/profile", H5mdFile::Data::floating);
  REQUIRE(prof);
  CHECK(f.doubles(*prof, 0) == std::vector<double>{1.0, 2.0});
  try {
    (void)f.element("/observables/energy/step", H5mdFile::Data::floating);
    FAIL("integer steps read as floating point");
  } catch (const H5mdReadError& err) {
    CHECK(mentions(err, "/observables/energy/step holds integers; expected floating-point numbers"));
  }
  fs::remove(p);
}

TEST_CASE("complete: only a finished output without a pending journal") {
  const fs::path done = write_output("reader-done", true), open = write_output("reader-open", false);
  CHECK(modmd::h5md_complete(done.string()));
  CHECK_FALSE(modmd::h5md_complete(open.string()));
  CHECK_FALSE(modmd::h5md_complete((done.string() + ".missing")));
  const fs::path journal = modmd::H5mdWriter::journal_of(done);
  {
    std::FILE* j = std::fopen(journal.c_str(), "w");
    REQUIRE(j);
    std::fputs("pending", j);
    std::fclose(j);
  }
  CHECK_FALSE(modmd::h5md_complete(done.string()));
  fs::remove(journal);
  fs::remove(done);
  fs::remove(open);
}

TEST_CASE("frames: the frame asked for, elements matched by step, errors naming the frame") {
  const fs::path p = write_output("reader-frame", true);
  const H5mdFrameReader last(p.string(), 2, -1);
  CHECK(last.size() == 3);
  CHECK(last.frame_index() == 1);
  CHECK_FALSE(last.has_radius());
  const auto fr = last.read();
  CHECK(fr.x[0] == doctest::Approx(1.5));
  CHECK(fr.v == std::vector<double>{1, 2, 3, 4, 5, 6});
  CHECK(fr.id == std::vector<std::int64_t>{7, 8, 9});
  REQUIRE(fr.edges);
  CHECK(*fr.edges == std::vector<double>{4.0, 5.0});
  CHECK(fr.periodic == std::vector<bool>{true, false});
  CHECK(H5mdFrameReader(p.string(), 2, 0).read().x[0] == doctest::Approx(0.5));
  try {
    H5mdFrameReader(p.string(), 2, 2);
    FAIL("a frame that does not exist");
  } catch (const H5mdReadError& err) {
    CHECK(err.cause == H5mdReadError::Cause::frame);
    CHECK(mentions(err, "has 2 position frames"));
  }
  try {
    H5mdFrameReader(p.string(), 3, 0);
    FAIL("a 2D file read as 3D");
  } catch (const H5mdReadError& err) {
    CHECK(err.cause == H5mdReadError::Cause::file);
    CHECK(mentions(err, "the file is 2-dimensional"));
  }
  CHECK(H5mdFrameReader::dimension_of(p.string()) == 2);
  fs::remove(p);
}

TEST_CASE("not a file, not HDF5") {
  CHECK_THROWS_AS(H5mdFile("/nonexistent/out.h5"), H5mdReadError);
  CHECK_THROWS_AS(H5mdFile("/dev/zero"), H5mdReadError);
  const fs::path t = fs::temp_directory_path() / ("reader-text-" + std::to_string(getpid()) + ".h5");
  {
    std::FILE* f = std::fopen(t.c_str(), "w");
    REQUIRE(f);
    std::fputs("not hdf5", f);
    std::fclose(f);
  }
  try {
    H5mdFile x(t.string());
    FAIL("a text file opened as HDF5");
  } catch (const H5mdReadError& err) {
    CHECK(mentions(err, "not an HDF5 file"));
  }
  fs::remove(t);
}
