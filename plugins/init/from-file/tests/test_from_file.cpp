// from-file: extended XYZ (3D, 2D, several frames), H5MD written by modmd itself and by hand,
// and the error messages. Runs in a scratch working directory (see CMakeLists.txt).
#include <doctest/doctest.h>
#include <hdf5.h>

#include <fstream>
#include <map>
#include <memory>
#include <modmd/h5md.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "scene_helpers.hpp"

using namespace modmd;

namespace {

void write(const std::string& name, const std::string& text) {
  std::ofstream out(name, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

// A scene and its initialized Simulation (the Simulation keeps a reference to the scene).
template <int D>
struct Loaded {
  Scene scene;
  std::unique_ptr<Simulation<D>> sim;
  explicit Loaded(const std::string& toml, const std::string& output = "")
      : scene(load_scene_text(toml, "<test scene>", {}, output)) {
    sim = std::make_unique<Simulation<D>>(scene);
    sim->initialize();
  }
  Particles<D>& p() { return sim->particles(); }
  Box<D>& box() { return sim->box(); }
};

// The diagnostics of a scene that must fail while instantiating or initializing.
template <int D>
std::string error_of(const std::string& toml) {
  try {
    Loaded<D> l(toml);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "(no error)";
}

// [system], a from-file [[init]] (path on line 6, `extra` from line 7 on) and [run].
std::string from_file_scene(int dim, const std::string& path, const std::string& extra = "", int steps = 0) {
  return "[system]\ndimension = " + std::to_string(dim) + "\n\n[[init]]\nplugin = \"from-file\"\npath = \"" + path +
         "\"\n" + extra + "\n[run]\nsteps = " + std::to_string(steps) + "\n";
}

// Index of each id.
template <int D>
std::map<std::int64_t, std::size_t> by_id(const Particles<D>& p) {
  std::map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < p.size(); ++i) m[p.id[i]] = i;
  return m;
}

const char* kThree =
    "3\n"
    "Lattice=\"10.0 0.0 0.0 0.0 12.5 0.0 0.0 0.0 14.0\" "
    "Properties=species:S:1:pos:R:3:velo:R:3:charge:R:1:radius:R:1:id:I:1 Time=1.5 comment=\"a b  c\" pbc=\"T F T\"\n"
    "Ar 1.0 2.0 3.0   0.1 -0.2 0.3   -1 0.5 7\n"
    "Ar 4.25 5.5 6.75 1e-3 2E-3 -3e-3 1 0.75 3\n"
    "Ne 9.5 0.125 13.0 0 0 0         0 1.0 12\n";

}  // namespace

TEST_CASE("extended XYZ in 3D: box, pbc, positions, velocities, radius, ids") {
  write("three.xyz", kThree);
  Loaded<3> l(from_file_scene(3, "three.xyz", "\n[[init]]\nplugin = \"random\"\ncount = 1\n"));
  auto& p = l.p();
  REQUIRE(p.size() == 4);
  CHECK(l.box().length(0) == 10.0);
  CHECK(l.box().length(1) == 12.5);
  CHECK(l.box().length(2) == 14.0);
  CHECK(l.box().periodic(0));
  CHECK_FALSE(l.box().periodic(1));
  CHECK(l.box().periodic(2));
  CHECK(p.x[0] == Vec<3>{1.0, 2.0, 3.0});
  CHECK(p.x[1] == Vec<3>{4.25, 5.5, 6.75});
  CHECK(p.x[2] == Vec<3>{9.5, 0.125, 13.0});
  CHECK(p.v[0] == Vec<3>{0.1, -0.2, 0.3});
  CHECK(p.v[1] == Vec<3>{1e-3, 2e-3, -3e-3});
  CHECK(p.v[2] == Vec<3>{0, 0, 0});
  REQUIRE(p.has_field("radius"));
  const auto& r = p.field("radius");
  CHECK(r[0] == 0.5);
  CHECK(r[1] == 0.75);
  CHECK(r[2] == 1.0);
  CHECK(p.id[0] == 7);
  CHECK(p.id[1] == 3);
  CHECK(p.id[2] == 12);
  CHECK(p.id[3] == 13);  // the next initializer continues after the largest id of the file
  CHECK(p.inv_mass[0] == 1.0);
}

TEST_CASE("extended XYZ: mass, default Properties, no radius requested without a radius column") {
  write("plain.xyz",
        "2\nLattice=\"5 0 0 0 5 0 0 0 5\"\n"
        "H 1 1 1\n"
        "H 2 2 2\n");
  Loaded<3> l(from_file_scene(3, "plain.xyz", "mass = 4.0\n"));
  REQUIRE(l.p().size() == 2);
  CHECK_FALSE(l.p().has_field("radius"));
  CHECK(l.p().inv_mass[1] == 0.25);
  CHECK(l.p().id[0] == 0);
  CHECK(l.p().id[1] == 1);
  CHECK(l.p().x[1] == Vec<3>{2, 2, 2});
  CHECK(l.box().periodic(0));  // pbc absent: periodic
  CHECK(l.box().periodic(1));
  CHECK(l.box().periodic(2));
}

TEST_CASE("extended XYZ: bracketed Lattice and pbc values, CRLF line ends") {
  write("brackets.xyz",
        "1\r\nLattice=[[5, 0, 0], [0, 6, 0], [0, 0, 7]] pbc=[T, F, T] Properties=species:S:1:pos:R:3\r\n"
        "A 1 2 3\r\n");
  Loaded<3> l(from_file_scene(3, "brackets.xyz"));
  REQUIRE(l.p().size() == 1);
  CHECK(l.box().length(1) == 6.0);
  CHECK(l.box().length(2) == 7.0);
  CHECK_FALSE(l.box().periodic(1));
  CHECK(l.p().x[0] == Vec<3>{1, 2, 3});
}

TEST_CASE("extended XYZ in 2D: 9-entry lattice with z = 0 columns, and a 4-entry lattice") {
  write("flat3.xyz",
        "2\nLattice=\"8 0 0 0 9 0 0 0 1\" Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1 "
        "pbc=\"T T F\"\n"
        "A 1.5 2.5 0  0.5 -0.5 0  0.25 4\n"
        "A 3.5 4.5 0 -1.5  1.5 0  0.5  9\n");
  Loaded<2> a(from_file_scene(2, "flat3.xyz"));
  REQUIRE(a.p().size() == 2);
  CHECK(a.box().length(0) == 8.0);
  CHECK(a.box().length(1) == 9.0);
  CHECK(a.box().periodic(0));
  CHECK(a.box().periodic(1));
  CHECK(a.p().x[1] == Vec<2>{3.5, 4.5});
  CHECK(a.p().v[1] == Vec<2>{-1.5, 1.5});
  CHECK(a.p().field("radius")[0] == 0.25);
  CHECK(a.p().id[1] == 9);

  write("flat2.xyz",
        "1\nLattice=\"6 0 0 7\" Properties=species:S:1:pos:R:2:velo:R:2 pbc=\"F T\"\n"
        "A 1.25 2.75 0.5 0.25\n");
  Loaded<2> b(from_file_scene(2, "flat2.xyz"));
  REQUIRE(b.p().size() == 1);
  CHECK(b.box().length(0) == 6.0);
  CHECK(b.box().length(1) == 7.0);
  CHECK_FALSE(b.box().periodic(0));
  CHECK(b.box().periodic(1));
  CHECK(b.p().x[0] == Vec<2>{1.25, 2.75});
  CHECK(b.p().v[0] == Vec<2>{0.5, 0.25});

  write("notflat.xyz",
        "1\nLattice=\"8 0 0 0 9 0 0 0 1\" Properties=species:S:1:pos:R:3\n"
        "A 1 2 0.5\n");
  const std::string e = error_of<2>(from_file_scene(2, "notflat.xyz"));
  CHECK_MESSAGE(e.find("notflat.xyz:3:") != std::string::npos, e);
  CHECK_MESSAGE(e.find("z = 0.5 but the scene is two-dimensional") != std::string::npos, e);
}

TEST_CASE("extended XYZ with two frames: frame picks one, negative counts from the end") {
  write("two.xyz",
        "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:pos:R:3 step=0\n"
        "A 1 1 1\n"
        "A 2 2 2\n"
        "3\nLattice=\"11 0 0 0 11 0 0 0 11\" Properties=species:S:1:pos:R:3 step=100\n"
        "A 1.5 1 1\n"
        "A 2.5 2 2\n"
        "A 3.5 3 3\n"
        "\n");
  for (const auto& [frame, n, L] : std::vector<std::tuple<int, std::size_t, double>>{
           {0, 2, 10.0}, {1, 3, 11.0}, {-1, 3, 11.0}, {-2, 2, 10.0}}) {
    const int f = frame;
    CAPTURE(f);
    Loaded<3> l(from_file_scene(3, "two.xyz", "frame = " + std::to_string(frame) + "\n"));
    CHECK(l.p().size() == n);
    CHECK(l.box().length(2) == L);
    CHECK(l.p().x[1][0] == (n == 2 ? 2.0 : 2.5));
  }
  Loaded<3> last(from_file_scene(3, "two.xyz"));  // default: the last frame
  CHECK(last.p().size() == 3);

  const std::string e = error_of<3>(from_file_scene(3, "two.xyz", "frame = 2\n"));
  CHECK_MESSAGE(e.find("<test scene>:7:") != std::string::npos, e);  // at the frame key
  CHECK_MESSAGE(e.find("'frame': frame 2 does not exist: 'two.xyz' has 2 frames") != std::string::npos, e);
  CHECK(error_of<3>(from_file_scene(3, "two.xyz", "frame = -3\n")).find("frame -3 does not exist") !=
        std::string::npos);
}

TEST_CASE("error messages: missing file, non-orthorhombic lattice, missing pos column, malformed lines") {
  SUBCASE("missing file") {
    const std::string e = error_of<3>(from_file_scene(3, "nothere.xyz"));
    CHECK_MESSAGE(e.find("<test scene>:6:") != std::string::npos, e);  // the scene line of path
    CHECK_MESSAGE(e.find("init[0] (from-file): 'path': cannot open 'nothere.xyz' (relative to the working "
                         "directory") != std::string::npos,
                  e);
    CHECK_MESSAGE(e.find("No such file or directory") != std::string::npos, e);
    CHECK(error_of<3>(from_file_scene(3, "nothere.h5")).find("cannot open 'nothere.h5'") != std::string::npos);
  }
  SUBCASE("non-orthorhombic lattice") {
    write("tri.xyz",
          "1\nLattice=\"10 0 0 2.5 10 0 0 0 10\" Properties=species:S:1:pos:R:3\n"
          "A 1 1 1\n");
    const std::string e = error_of<3>(from_file_scene(3, "tri.xyz"));
    CHECK_MESSAGE(e.find("tri.xyz:2: the Lattice is not orthorhombic (entry x of cell vector a2 is 2.5)") !=
                      std::string::npos,
                  e);
  }
  SUBCASE("missing pos column") {
    write("nopos.xyz",
          "1\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:velo:R:3\n"
          "A 1 1 1\n");
    const std::string e = error_of<3>(from_file_scene(3, "nopos.xyz"));
    CHECK_MESSAGE(e.find("nopos.xyz:2: Properties has no 'pos' column") != std::string::npos, e);
    CHECK_MESSAGE(e.find("the columns are species:S:1:velo:R:3") != std::string::npos, e);
  }
  SUBCASE("too few columns") {
    write("short.xyz",
          "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:pos:R:3\n"
          "A 1 1 1\n"
          "A 1 1\n");
    const std::string e = error_of<3>(from_file_scene(3, "short.xyz"));
    CHECK_MESSAGE(e.find("short.xyz:4: expected 4 columns (species:S:1:pos:R:3), found 3") != std::string::npos, e);
  }
  SUBCASE("not a number") {
    write("nan.xyz",
          "1\nLattice=\"10 0 0 0 10 0 0 0 10\"\n"
          "A 1 x 1\n");
    const std::string e = error_of<3>(from_file_scene(3, "nan.xyz"));
    CHECK_MESSAGE(e.find("nan.xyz:3: column 3 (pos y): expected a finite number, found 'x'") != std::string::npos, e);
  }
  SUBCASE("bad count line and truncated frame") {
    write("count.xyz", "two\ncomment\n");
    CHECK(error_of<3>(from_file_scene(3, "count.xyz"))
              .find("count.xyz:1: expected the number of atoms of frame 0 (an integer >= 0), found 'two'") !=
          std::string::npos);
    write("cut.xyz", "3\nLattice=\"10 0 0 0 10 0 0 0 10\"\nA 1 1 1\n");
    CHECK(error_of<3>(from_file_scene(3, "cut.xyz"))
              .find("cut.xyz:4: the file ends inside frame 0: expected 3 atom lines, found 1") != std::string::npos);
  }
  SUBCASE("duplicate ids") {
    write("dup.xyz",
          "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:pos:R:3:id:I:1\n"
          "A 1 1 1 5\n"
          "A 2 2 2 5\n");
    CHECK(error_of<3>(from_file_scene(3, "dup.xyz")).find("the particle id 5 occurs twice") != std::string::npos);
  }
  SUBCASE("no lattice: the box comes from [box], or it is an error") {
    write("nobox.xyz", "1\nProperties=species:S:1:pos:R:3\nA 1 1 1\n");
    CHECK(error_of<3>(from_file_scene(3, "nobox.xyz")).find("'nobox.xyz' has no box") != std::string::npos);
    Loaded<3> l("[system]\ndimension = 3\n[box]\nlengths = [3, 4, 5]\n[[init]]\nplugin = \"from-file\"\n"
                "path = \"nobox.xyz\"\n[run]\nsteps = 0\n");
    CHECK(l.box().length(1) == 4.0);
    CHECK(l.p().size() == 1);
  }
  SUBCASE("format") {
    write("conf.dat", "1\n\nA 1 1 1\n");
    const std::string e = error_of<3>(from_file_scene(3, "conf.dat"));
    CHECK_MESSAGE(e.find("cannot tell the format of 'conf.dat' from its extension '.dat'") != std::string::npos, e);
    Loaded<3> l(from_file_scene(3, "conf.dat", "format = \"extxyz\"\n[box]\nlengths = [2, 2, 2]\n"));
    CHECK(l.p().size() == 1);
    write("text.h5", "1\n\nA 1 1 1\n");
    CHECK(error_of<3>(from_file_scene(3, "text.h5")).find("text.h5: not an HDF5 file") != std::string::npos);
  }
}

namespace {
const char* kMelt = R"([system]
dimension = 3
seed = 2024

[[init]]
plugin = "lattice"
lattice = "fcc"
cells = [4, 4, 4]
density = 0.8442

[[init]]
plugin = "maxwell-boltzmann"
temperature = 1.44

[neighbours]
plugin = "cell-list"
skin = 0.3

[[force]]
plugin = "lennard-jones"
epsilon = 1.0
sigma = 1.0
cutoff = 2.5

[integrator]
plugin = "velocity-verlet"
dt = 0.005

[output]
trajectory_every = 50

[run]
steps = 100
)";

// The same particles (matched by id), bit for bit. The file holds wrapped positions (with the
// image counters adjusted); `want` may be unwrapped in memory, so it is wrapped the same way here.
template <int D>
void check_same(const Particles<D>& want, const Box<D>& want_box, const Particles<D>& got, const Box<D>& got_box,
                bool image = true) {
  REQUIRE(got.size() == want.size());
  for (int k = 0; k < D; ++k) {
    CHECK(got_box.length(k) == want_box.length(k));
    CHECK(got_box.periodic(k) == want_box.periodic(k));
  }
  const auto index = by_id(got);
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    const auto it = index.find(want.id[i]);
    REQUIRE(it != index.end());
    const std::size_t j = it->second;
    Vec<D> x = want.x[i];
    IVec<D> im = want.has_image() ? want.image[i] : IVec<D>{};
    want_box.wrap(x, im);
    if (got.x[j] != x || got.v[j] != want.v[i] || (image && got.image[j] != im)) {
      ++mismatches;
      MESSAGE("id " << want.id[i] << " differs");
    }
  }
  CHECK(mismatches == 0);
}
}  // namespace

TEST_CASE("H5MD written by a modmd run reads back bit for bit (last frame, first frame, image counters)") {
  // The run that writes the file; keep its final state for the comparison.
  Loaded<3> w(kMelt, "melt.h5");
  w.sim->run();
  bool crossed = false;
  for (const auto& im : w.p().image) crossed |= im != IVec<3>{};
  CHECK(crossed);  // otherwise the image comparison below proves little

  // Reading with output enabled: image counters are allocated and filled from the file.
  const std::string back = from_file_scene(3, "melt.h5", "\n[output]\ntrajectory_every = 1\n");
  Loaded<3> r(back, "unused.h5");
  REQUIRE(r.p().has_image());
  check_same(w.p(), w.box(), r.p(), r.box());
  CHECK_FALSE(r.p().has_field("radius"));

  // Frame 0 is the initial state: lattice + Maxwell-Boltzmann, the same scene initialized only.
  const Scene s0 = load_scene_text(kMelt, "<t>", {}, "melt0.h5");
  run_scene(s0);
  Loaded<3> init(kMelt);
  Loaded<3> r0(from_file_scene(3, "melt0.h5", "frame = 0\n"));
  check_same(init.p(), init.box(), r0.p(), r0.box(), false);
  Loaded<3> r1(from_file_scene(3, "melt0.h5", "frame = -2\nformat = \"h5md\"\n"));  // step 50
  Loaded<3> rl(from_file_scene(3, "melt0.h5", "frame = -1\n"));                     // step 100
  check_same(w.p(), w.box(), rl.p(), rl.box(), false);
  CHECK(r1.p().x != rl.p().x);

  const std::string e = error_of<3>(from_file_scene(3, "melt0.h5", "frame = 3\n"));
  CHECK_MESSAGE(e.find("frame 3 does not exist: 'melt0.h5' has 3 position frames") != std::string::npos, e);
  const std::string e2 = error_of<2>(from_file_scene(2, "melt0.h5"));
  CHECK_MESSAGE(e2.find("melt0.h5: the file is 3-dimensional (/particles/all/box dimension = 3) but the scene is "
                        "2-dimensional") != std::string::npos,
                e2);
}

TEST_CASE("H5MD round trip of radii and ids through a run that started from extended XYZ (2D)") {
  write("disks.xyz",
        "3\nLattice=\"10 0 0 0 10 0 0 0 1\" Properties=species:S:1:pos:R:2:velo:R:2:radius:R:1:id:I:1\n"
        "A 1.0 1.0  0.5  0.25 0.5 10\n"
        "A 5.0 5.0 -0.5  0.75 0.25 20\n"
        "A 9.95 2.0  1.0 -1.0  0.125 30\n");
  const std::string toml = from_file_scene(2, "disks.xyz",
                                           "\n[integrator]\nplugin = \"velocity-verlet\"\ndt = 0.01\n"
                                           "[output]\ntrajectory_every = 5\n",
                                           10);
  Loaded<2> w(toml, "disks.h5");
  w.sim->run();
  Loaded<2> r(from_file_scene(2, "disks.h5"));
  REQUIRE(r.p().has_field("radius"));
  check_same(w.p(), w.box(), r.p(), r.box(), false);
  const auto index = by_id(r.p());
  CHECK(r.p().field("radius")[index.at(10)] == 0.5);
  CHECK(r.p().field("radius")[index.at(20)] == 0.25);
  CHECK(r.p().field("radius")[index.at(30)] == 0.125);
  CHECK(r.p().x[index.at(30)][0] < 10.0);  // wrapped, as written
}

TEST_CASE("H5MD with a time-independent box (edges dataset) and non-periodic axes") {
  {
    H5mdWriter out("static.h5", 3, "test", "", {true, false, true}, false, {4.0, 5.0, 6.0});
    const std::vector<double> x{0.5, 1.5, 2.5, 3.5, 4.5, 5.5};
    H5mdWriter::Frame f{0, 0.0, 2, x.data()};
    out.write_frame(f);
  }
  Loaded<3> r(from_file_scene(3, "static.h5"));
  REQUIRE(r.p().size() == 2);
  CHECK(r.box().length(0) == 4.0);
  CHECK(r.box().length(1) == 5.0);
  CHECK(r.box().length(2) == 6.0);
  CHECK(r.box().periodic(0));
  CHECK_FALSE(r.box().periodic(1));
  CHECK(r.box().periodic(2));
  CHECK(r.p().x[1] == Vec<3>{3.5, 4.5, 5.5});
  CHECK(r.p().v[1] == Vec<3>{0, 0, 0});
  CHECK(r.p().id[1] == 1);
}

namespace {
// A file as other H5MD writers (h5py) produce it: variable-length boundary strings, a D x D
// edges matrix, a time-independent id dataset, a position series without step.
// A dataset `n` of file type `type` and shape `dims` (none: a scalar) under g, from `data` of
// memory type `mem`.
void dataset(hid_t g, const char* n, hid_t type, std::vector<hsize_t> dims, hid_t mem, const void* data) {
  hid_t s = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(g, n, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(s);
}

// A new 3D H5MD file with the groups /particles/all/box (its dimension attribute set) and
// /particles/all/position; the caller closes all four.
struct H5mdSkeleton {
  hid_t file, all, box, position;
  explicit H5mdSkeleton(const char* name) : file(H5Fcreate(name, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    box = H5Gcreate2(file, "particles/all/box", lcpl, H5P_DEFAULT, H5P_DEFAULT);
    position = H5Gcreate2(file, "particles/all/position", lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    all = H5Gopen2(file, "particles/all", H5P_DEFAULT);
    const int d = 3;
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(box, "dimension", H5T_NATIVE_INT, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, &d);
    H5Aclose(a);
    H5Sclose(s);
  }
  ~H5mdSkeleton() {
    H5Gclose(all);
    H5Gclose(position);
    H5Gclose(box);
    H5Fclose(file);
  }
  H5mdSkeleton(const H5mdSkeleton&) = delete;
  H5mdSkeleton& operator=(const H5mdSkeleton&) = delete;
};

void write_foreign(const char* name, double off_diagonal) {
  const H5mdSkeleton h(name);
  const hid_t box = h.box;
  {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    const char* b[3] = {"none", "periodic", "periodic"};
    const hsize_t n = 3;
    hid_t s = H5Screate_simple(1, &n, nullptr);
    hid_t a = H5Acreate2(box, "boundary", t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, b);
    H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
  }
  const double edges[9] = {7, 0, 0, off_diagonal, 8, 0, 0, 0, 9};
  dataset(box, "edges", H5T_NATIVE_DOUBLE, {3, 3}, H5T_NATIVE_DOUBLE, edges);
  const float x[2][2][3] = {{{1, 2, 3}, {4, 5, 6}}, {{1.5f, 2.5f, 3.5f}, {4.5f, 5.5f, 6.5f}}};  // 2 frames
  dataset(h.position, "value", H5T_NATIVE_FLOAT, {2, 2, 3}, H5T_NATIVE_FLOAT, x);
  const std::int32_t id[2] = {42, 17};
  dataset(h.all, "id", H5T_NATIVE_INT32, {2}, H5T_NATIVE_INT32, id);
}
}  // namespace

TEST_CASE("H5MD from another writer: variable-length boundary, edges matrix, time-independent id") {
  write_foreign("foreign.h5md", 0.0);
  Loaded<3> r(from_file_scene(3, "foreign.h5md", "frame = 0\n"));
  REQUIRE(r.p().size() == 2);
  CHECK(r.box().length(0) == 7.0);
  CHECK(r.box().length(2) == 9.0);
  CHECK_FALSE(r.box().periodic(0));
  CHECK(r.box().periodic(1));
  CHECK(r.p().x[1] == Vec<3>{4, 5, 6});
  CHECK(r.p().id[0] == 42);
  CHECK(r.p().id[1] == 17);
  Loaded<3> last(from_file_scene(3, "foreign.h5md"));
  CHECK(last.p().x[0] == Vec<3>{1.5, 2.5, 3.5});

  write_foreign("sheared.h5", 0.5);
  const std::string e = error_of<3>(from_file_scene(3, "sheared.h5"));
  CHECK_MESSAGE(e.find("sheared.h5: the box is not orthorhombic (/particles/all/box/edges has the off-diagonal "
                       "entry [1, 0] = 0.5)") != std::string::npos,
                e);
}

namespace {
// An H5MD file with a periodic 10 x 10 x 10 box and a position series (2 frames of 2 particles)
// whose value has the HDF5 type `value_type` and whose step dataset is `step_type` with
// `steps` entries (0: no step dataset; -1: a scalar step interval of 10).
void write_series(const char* name, hid_t value_type, hid_t step_type, int steps,
                  const std::vector<double>& x = {1, 2, 3, 4, 5, 6, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5},
                  const std::vector<std::int32_t>& image = {}) {
  const H5mdSkeleton h(name);
  {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 8);
    const hsize_t n = 3;
    hid_t s = H5Screate_simple(1, &n, nullptr);
    hid_t a = H5Acreate2(h.box, "boundary", t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, "periodicperiodicperiodic");
    H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
  }
  const double edges[3] = {10, 10, 10};
  dataset(h.box, "edges", H5T_NATIVE_DOUBLE, {3}, H5T_NATIVE_DOUBLE, edges);
  dataset(h.position, "value", value_type, {2, 2, 3}, H5T_NATIVE_DOUBLE, x.data());
  const std::vector<double> step_values{0, 10, 20};
  if (steps > 0)
    dataset(h.position, "step", step_type, {static_cast<hsize_t>(steps)}, H5T_NATIVE_DOUBLE, step_values.data());
  if (steps < 0) dataset(h.position, "step", step_type, {}, H5T_NATIVE_DOUBLE, &step_values[1]);
  if (!image.empty()) dataset(h.all, "image", H5T_NATIVE_INT32, {2, 3}, H5T_NATIVE_INT32, image.data());
}
}  // namespace

TEST_CASE("H5MD: data types and the step dataset are checked, not converted") {
  SUBCASE("control: float positions, integer steps, one per frame") {
    write_series("good.h5", H5T_NATIVE_FLOAT, H5T_NATIVE_INT64, 2);
    Loaded<3> l(from_file_scene(3, "good.h5", "frame = 0\n"));
    CHECK(l.p().x[1] == Vec<3>{4, 5, 6});
    write_series("interval.h5", H5T_NATIVE_DOUBLE, H5T_NATIVE_INT32, -1);
    CHECK(Loaded<3>(from_file_scene(3, "interval.h5")).p().x[0] == Vec<3>{1.5, 2.5, 3.5});
  }
  SUBCASE("int32 positions") {
    write_series("int-pos.h5", H5T_NATIVE_INT32, H5T_NATIVE_INT64, 2);
    const std::string e = error_of<3>(from_file_scene(3, "int-pos.h5"));
    CHECK_MESSAGE(e.find("<test scene>:6:") != std::string::npos, e);
    CHECK_MESSAGE(e.find("'path': int-pos.h5: /particles/all/position/value holds integers; expected floating-point "
                         "numbers") != std::string::npos,
                  e);
  }
  SUBCASE("float steps") {
    write_series("float-steps.h5", H5T_NATIVE_DOUBLE, H5T_NATIVE_DOUBLE, 2);
    const std::string e = error_of<3>(from_file_scene(3, "float-steps.h5"));
    CHECK_MESSAGE(e.find("float-steps.h5: /particles/all/position/step holds floating-point numbers; expected "
                         "integers") != std::string::npos,
                  e);
    write_series("float-interval.h5", H5T_NATIVE_DOUBLE, H5T_NATIVE_DOUBLE, -1);
    CHECK(error_of<3>(from_file_scene(3, "float-interval.h5")).find("/step holds floating-point numbers") !=
          std::string::npos);
  }
  SUBCASE("a step dataset shorter or longer than the frames") {
    for (const int n : {1, 3}) {
      CAPTURE(n);
      write_series("steps.h5", H5T_NATIVE_DOUBLE, H5T_NATIVE_INT64, n);
      const std::string e = error_of<3>(from_file_scene(3, "steps.h5"));
      CHECK_MESSAGE(e.find("steps.h5: /particles/all/position/step has " + std::to_string(n) +
                           " entries but /particles/all/position/value has 2 frames; a time series has one step per "
                           "frame") != std::string::npos,
                    e);
    }
  }
}

TEST_CASE("positions outside the box: refused, or wrapped with wrap = true (image counters count the crossings)") {
  const char* header = "Lattice=\"10 0 0 0 10 0 0 0 10\" Properties=species:S:1:pos:R:3 pbc=\"T T F\"";
  write("out.xyz", std::string("3\n") + header + "\nA 1 1 1\nA -3 12 5\nA 5 5 25\n");
  const std::string e = error_of<3>(from_file_scene(3, "out.xyz"));
  CHECK_MESSAGE(e.find("<test scene>:6:") != std::string::npos, e);
  CHECK_MESSAGE(e.find("'path': out.xyz:4: particle 1 is outside the box: x = -3 is not in [0, 10) (a periodic axis); "
                       "set wrap = true to wrap positions into the box") != std::string::npos,
                e);
  // wrapped, with the image counters of a scene that keeps them; z is not periodic: kept
  Loaded<3> l(from_file_scene(3, "out.xyz", "wrap = true\n[output]\ntrajectory_every = 1\n"), "unused.h5");
  REQUIRE(l.p().has_image());
  CHECK(l.p().x[1] == Vec<3>{7, 2, 5});
  CHECK(l.p().image[1] == IVec<3>{-1, 1, 0});
  CHECK(l.p().x[2] == Vec<3>{5, 5, 25});
  CHECK(l.p().image[0] == IVec<3>{});

  write("far.xyz", std::string("1\n") + header + "\nA 1 1e17 1\n");
  const std::string far = error_of<3>(from_file_scene(3, "far.xyz", "wrap = true\n"));
  CHECK_MESSAGE(far.find("far.xyz:3: particle 0: y = 1e+17 is 1e+16 box lengths from the box, too far to wrap (its "
                         "image counter would overflow)") != std::string::npos,
                far);

  // H5MD: the file's image counters are kept and adjusted
  write_series("out.h5", H5T_NATIVE_DOUBLE, H5T_NATIVE_INT64, 0, {1, 2, 3, 4, 5, 6, 1, 2, 3, 14, 5, -0.5}, {2, 0, 0, 0, 3, 0});
  const std::string eh = error_of<3>(from_file_scene(3, "out.h5"));
  CHECK_MESSAGE(eh.find("out.h5: /particles/all/position frame 1, row 1: particle 1 is outside the box: x = 14 is not "
                        "in [0, 10)") != std::string::npos,
                eh);
  Loaded<3> h(from_file_scene(3, "out.h5", "wrap = true\n[output]\ntrajectory_every = 1\n"), "unused.h5");
  CHECK(h.p().x[1] == Vec<3>{4, 5, 9.5});
  CHECK(h.p().image[1] == IVec<3>{1, 3, -1});
  CHECK(h.p().image[0] == IVec<3>{2, 0, 0});
}
