// lubachevsky-stillinger: no overlaps by an independent all-pairs search (2D and 3D, mono- and
// polydisperse), jamming density and pressure, 2D bidisperse density, reproducibility, errors,
// the static check, the neighbour count of a jammed packing, and the packing written and read
// back. Runs in a scratch working directory (report files).
#include <fstream>
#include <set>
#include <vector>

#include "packing_helpers.hpp"

using namespace modmd;
using namespace packing_test;

namespace {

// The fast two-rate schedule of examples/packing-3d.toml (bench/packing used it until the
// neighbour lists made plain LS fit the time budget): dense, not jammed (docs/packing.md).
const char* kFast = "growth_rate = 0.03\nfinal_growth_rate = 1.0\nswitch_pressure = 1e3\n";

template <int D>
void check_no_overlap(const std::string& toml, int count, double phi_expected = -1) {
  Loaded<D> l(toml);
  REQUIRE(l.p().size() == static_cast<std::size_t>(count));
  const double g = min_relative_gap<D>(l.p(), l.box());
  INFO("min relative gap " << g);
  CHECK(g >= -1e-10);
  const double phi = packing_fraction<D>(l.p(), l.box());
  if (phi_expected > 0) CHECK(phi == doctest::Approx(phi_expected).epsilon(1e-9));
  // mean radius 1 and velocities zero
  const auto& R = l.p().field("radius");
  double mean = 0;
  for (double r : R) mean += r;
  CHECK(mean / count == doctest::Approx(1.0).epsilon(1e-12));
  for (auto& v : l.p().v)
    for (int k = 0; k < D; ++k) CHECK(v[k] == 0.0);
}

}  // namespace

TEST_CASE("ls: no overlaps, 3D monodisperse, jammed") {
  check_no_overlap<3>(ls_scene(3, 500, kFast), 500);
}
TEST_CASE("ls: no overlaps, 3D polydisperse, target packing fraction") {
  check_no_overlap<3>(ls_scene(3, 600, "radii = [1.0, 1.5, 2.0]\nfractions = [0.5, 0.3, 0.2]\npacking_fraction = 0.6"),
                      600, 0.6);
}
TEST_CASE("ls: no overlaps, 3D polydisperse, jammed") {
  check_no_overlap<3>(ls_scene(3, 600, std::string(kFast) + "radii = [1.0, 1.4]"), 600);
}
TEST_CASE("ls: no overlaps, 2D monodisperse and bidisperse") {
  check_no_overlap<2>(ls_scene(2, 500, "packing_fraction = 0.8"), 500, 0.8);
  check_no_overlap<2>(ls_scene(2, 800, "radii = [1.0, 1.4]"), 800);
}

TEST_CASE("ls: polydisperse ratios and fractions are kept") {
  Loaded<3> l(ls_scene(3, 400, "radii = [1.0, 2.0]\nfractions = [3, 1]\npacking_fraction = 0.5"));
  std::map<double, int> n;
  for (double r : l.p().field("radius")) ++n[std::round(r * 1e9) / 1e9];
  REQUIRE(n.size() == 2);
  CHECK(n.begin()->second == 300);
  CHECK(n.rbegin()->first / n.begin()->first == doctest::Approx(2.0));
}

TEST_CASE("ls: 3D N = 500 jams (reduced pressure >= 1e12) near random close packing") {
  Loaded<3> l(ls_scene(3, 500, std::string(kFast) + "report = \"ls500.json\""));
  const auto r = read_report("ls500.json");
  CHECK(r.at("reduced_pressure") >= 1e12);
  CHECK(r.at("packing_fraction") >= 0.62);
  CHECK(r.at("packing_fraction") <= 0.66);
  CHECK(packing_fraction<3>(l.p(), l.box()) == doctest::Approx(r.at("packing_fraction")).epsilon(1e-9));
}

// The benchmark configuration (bench/packing/ls3d.toml, timed by bench/packing/run.sh):
// plain LS at growth rate 0.03 to the end, jammed: it keeps its pressure at fixed radii.
const char* kBench = "growth_rate = 0.03\ncheck_static = true\n";

void check_jammed_4000(std::uint64_t seed, const std::string& report) {
  Loaded<3> l(ls_scene(3, 4000, std::string(kBench) + "report = \"" + report + "\"", seed));
  const auto r = read_report(report);
  INFO("seed " << seed << ": phi " << r.at("packing_fraction") << " Z " << r.at("reduced_pressure") << " static "
               << r.at("static_pressure"));
  MESSAGE("plain LS N = 4000, seed " << seed << ": phi " << r.at("packing_fraction") << ", Z "
                                     << r.at("reduced_pressure") << ", static " << r.at("static_pressure") << ", "
                                     << r.at("cpu_seconds") << " CPU s, " << r.at("events") << " events");
  CHECK(r.at("reduced_pressure") >= 1e12);
  CHECK(r.at("static_pressure") >= 1e11);
  CHECK(r.at("packing_fraction") >= 0.635);
  CHECK(min_relative_gap<3>(l.p(), l.box()) >= -1e-10);
}

TEST_CASE("ls: 3D N = 4000 from random points: phi >= 0.635, reduced pressure >= 1e12, jammed") {
  check_jammed_4000(7, "ls4000.json");
}

// The benchmark's scene seeds 1, 2, 3 (docs/packing.md): long.
TEST_CASE("ls long: 3D N = 4000, plain LS, benchmark seeds 1-3: phi >= 0.635, Z >= 1e12, static >= 1e11") {
  for (std::uint64_t seed : {1, 2, 3}) check_jammed_4000(seed, "ls4000c.json");
}

TEST_CASE("ls: 2D bidisperse 50:50, ratio 1.4, N = 4000: phi >= 0.82") {
  Loaded<2> l(ls_scene(2, 4000, "radii = [1.0, 1.4]\nfractions = [0.5, 0.5]\nreport = \"ls2d.json\""));
  const auto r = read_report("ls2d.json");
  INFO("phi " << r.at("packing_fraction") << " Z " << r.at("reduced_pressure"));
  CHECK(r.at("reduced_pressure") >= 1e12);
  CHECK(r.at("packing_fraction") >= 0.82);
  CHECK(min_relative_gap<2>(l.p(), l.box()) >= -1e-10);
}

TEST_CASE("ls: same seed, same packing; different seeds, different packings") {
  auto positions = [](std::uint64_t seed, const std::string& extra) {
    Loaded<3> l(ls_scene(3, 300, "packing_fraction = 0.55\n" + extra, seed));
    std::vector<double> out;
    for (auto& x : l.p().x) out.insert(out.end(), x.begin(), x.end());
    out.push_back(l.box().length(0));
    return out;
  };
  const auto a = positions(11, ""), b = positions(11, ""), c = positions(12, "");
  CHECK(a == b);
  CHECK(a != c);
  // the plugin's own seed overrides the scene's stream
  CHECK(positions(11, "seed = 5") == positions(12, "seed = 5"));
  CHECK(positions(11, "seed = 5") != positions(11, "seed = 6"));
}

TEST_CASE("ls: too few particles and bad options are reported") {
  CHECK_THROWS(Loaded<3>(ls_scene(3, 5, "")));
  CHECK_THROWS_AS(Loaded<3>(ls_scene(3, 100, "radii = [1.0, 2.0]\nfractions = [1.0]")), SceneError);
  CHECK_THROWS_AS(Loaded<3>(ls_scene(3, 100, "radii = [1.0, -2.0]")), SceneError);
}

// Jamming at fixed radii (check_static): a jammed packing keeps its reduced pressure when the
// growth stops (elastic hard spheres in their cages); the fast two-rate schedule's Z = 1e12 is a
// growth-driven pressure that falls to ~1e4-1e5 (docs/packing.md), so only plain LS is checked.
TEST_CASE("ls: plain LS keeps its pressure at fixed radii (static check)") {
  Loaded<3> l(ls_scene(3, 500, "growth_rate = 0.03\ncheck_static = true\nreport = \"ls500s.json\""));
  const auto r = read_report("ls500s.json");
  INFO("Z " << r.at("reduced_pressure") << " static " << r.at("static_pressure"));
  CHECK(r.at("reduced_pressure") >= 1e12);
  CHECK(r.at("static_pressure") >= 1e11);
  CHECK(min_relative_gap<3>(l.p(), l.box()) >= -1e-10);
  Loaded<3> f(ls_scene(3, 500, std::string(kFast) + "check_static = true\nreport = \"ls500f.json\""));
  const auto rf = read_report("ls500f.json");
  MESSAGE("two-rate schedule, N = 500: Z " << rf.at("reduced_pressure") << ", static " << rf.at("static_pressure"));
  CHECK(rf.at("static_pressure") > 0);  // measured (the value is documented, not asserted)
  CHECK(min_relative_gap<3>(f.p(), f.box()) >= -1e-10);
}

// Neighbour count against the structure of real random close packings (thesis Fig. 3.13 compares
// with Mason 1968, Nature 217, 733): no centre closer than one diameter, and the split second peak
// of the radial distribution function at r = sqrt(3) d and r = 2 d (Mason 1968; Bernal 1960s ball
// packings; Finney 1970, Proc. R. Soc. A 319, 479) with the dip between and the sharp drop just
// above 2 d. Counted here by brute force over all pairs (independent of the analyzer), shells of
// 0.04 d normalised by the shell area (g(r) up to a constant).
TEST_CASE("ls: neighbour count of a jammed packing: split second peak at sqrt(3) d and 2 d") {
  Loaded<3> l(ls_scene(3, 1000, "growth_rate = 0.03"));
  const auto& P = l.p();
  const auto& R = P.field("radius");
  const std::size_t n = P.size();
  double d = 0;
  for (double r : R) d += 2 * r;
  d /= static_cast<double>(n);
  std::vector<double> shell(80, 0.0);  // [0, 3.2) d in 0.04 d
  double below = 0, contact = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double r2 = 0;
      for (int k = 0; k < 3; ++k) {
        double x = P.x[i][k] - P.x[j][k];
        x -= l.box().length(k) * std::round(x / l.box().length(k));
        r2 += x * x;
      }
      const double r = std::sqrt(r2) / d;
      if (r < 1 - 1e-9) below += 2;
      if (r < 1 + 1e-6) contact += 2;
      const auto b = static_cast<std::size_t>(r / 0.04);
      if (b < shell.size()) shell[b] += 2;
    }
  auto g = [&](double r0) {  // shell [r0, r0 + 0.04) per particle, divided by its mid radius squared
    const auto b = static_cast<std::size_t>(std::lround(r0 / 0.04));
    const double m = (static_cast<double>(b) + 0.5) * 0.04;
    return shell[b] / static_cast<double>(n) / (m * m);
  };
  INFO("g(1.72) " << g(1.72) << " g(1.80) " << g(1.80) << " g(1.96) " << g(1.96) << " g(2.00) " << g(2.00));
  CHECK(below == 0);
  // contacts: between the isostatic 6 (1 - rattlers) and Bernal & Mason's ~6.4 (Nature 188, 910)
  CHECK(contact / static_cast<double>(n) > 5.0);
  CHECK(contact / static_cast<double>(n) < 6.5);
  CHECK(g(1.72) > 1.05 * g(1.80));  // first sub-peak at sqrt(3) = 1.732 above the dip
  CHECK(g(1.96) > 1.15 * g(1.80));  // second sub-peak just below 2
  CHECK(g(2.00) < 0.75 * g(1.96));  // sharp drop above 2 d
  CHECK(g(1.00) > 5 * g(1.96));     // the contact peak dominates
}

// Very slow growth crystallises (docs/packing.md): N = 500 at growth rate 3e-4 against 0.1, both
// with the two-rate schedule (final rate 1.0 above Z = 1e3). Reference: fcc Q6 = 0.5745 and
// crystalline fraction 1 (analyzer-reference test); amorphous packings Q6 ~ 1/sqrt(bonds) < 0.1.
TEST_CASE("ls long: very slow growth ends denser and crystalline") {
  auto measure = [](const std::string& rate) {
    const Scene sc = load_scene_text(ls_scene(3, 500, "growth_rate = " + rate + "\nfinal_growth_rate = 1.0\n"
                                                      "switch_pressure = 1e3\n", 1) +
                                         "[[analyzer]]\nplugin = \"packing\"\nevery = 1\n",
                                     "<test scene>", {}, "");
    std::map<std::string, double> m;
    RunOptions o;
    o.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) { m[name] = v; };
    run_scene(sc, o);
    return m;
  };
  const auto fast = measure("0.1"), slow = measure("3e-4");
  INFO("fast: phi " << fast.at("packing_fraction") << " Q6 " << fast.at("q6_global") << " crystalline "
                    << fast.at("crystalline_fraction"));
  INFO("slow: phi " << slow.at("packing_fraction") << " Q6 " << slow.at("q6_global") << " crystalline "
                    << slow.at("crystalline_fraction"));
  CHECK(fast.at("q6_global") < 0.1);
  CHECK(fast.at("crystalline_fraction") < 0.05);
  CHECK(slow.at("packing_fraction") > fast.at("packing_fraction") + 0.02);
  CHECK(slow.at("packing_fraction") > 0.65);  // above random close packing
  CHECK(slow.at("q6_global") > 0.2);
  CHECK(slow.at("crystalline_fraction") > 0.5);
}

// Isostatic contact network (docs/packing.md): a mechanically stable packing of frictionless
// spheres has 2D = 6 contacts per non-rattler (Alexander 1998; Donev, Torquato, Stillinger 2005,
// PRE 71, 011105; O'Hern et al. 2003, PRE 68, 011306) and a few per cent rattlers. LS reaches it
// only with a slow final compression: 0.03 up to Z = 1e3, then 0.003, to Z = 1e10 (gaps of the
// contacts ~ 1e-10 d, near-contact gaps > 1e-5 d, so the tolerance 1e-6 lies on the plateau).
// Against it, plain LS at 0.03 stays below (5.5 per non-rattler, 11 % rattlers at N = 1000).
TEST_CASE("ls long: slow final compression gives an isostatic contact network") {
  auto measure = [](const std::string& opts) {
    const Scene sc = load_scene_text(ls_scene(3, 500, opts) +
                                         "[[analyzer]]\nplugin = \"packing\"\nevery = 1\ncontact_tolerance = 1e-6\n",
                                     "<test scene>", {}, "");
    std::map<std::string, double> m;
    RunOptions o;
    o.on_scalar = [&](const std::string& name, std::uint64_t, double, double v) { m[name] = v; };
    run_scene(sc, o);
    return m;
  };
  const auto fast = measure("growth_rate = 0.03\nmax_pressure = 1e10\n");
  const auto slow =
      measure("growth_rate = 0.03\nfinal_growth_rate = 0.003\nswitch_pressure = 1e3\nmax_pressure = 1e10\n");
  MESSAGE("0.03: z_nr " << fast.at("contact_number_nr") << " rattlers " << fast.at("rattler_fraction"));
  MESSAGE("0.003: z_nr " << slow.at("contact_number_nr") << " rattlers " << slow.at("rattler_fraction"));
  CHECK(slow.at("contact_number_nr") == doctest::Approx(6.0).epsilon(0.03));  // 6 within 3 %
  CHECK(slow.at("rattler_fraction") < 0.06);
  CHECK(slow.at("contact_number_nr") > fast.at("contact_number_nr") + 0.15);
  CHECK(slow.at("min_gap") >= -1e-10);
}

TEST_CASE("ls: steps = 0 with trajectory_every = 1 writes the packing; from-file reads it back") {
  const std::string toml = ls_scene(3, 300, "packing_fraction = 0.5") +
                           "[output]\nfile = \"ls-roundtrip.h5\"\ntrajectory_every = 1\nvelocities = false\n";
  run_scene(load_scene_text(toml, "<test scene>", {}, ""));
  Loaded<3> direct(ls_scene(3, 300, "packing_fraction = 0.5"));
  Loaded<3> back("[system]\ndimension = 3\n[[init]]\nplugin = \"from-file\"\npath = \"ls-roundtrip.h5\"\n[run]\nsteps = 0\n");
  REQUIRE(back.p().size() == 300);
  CHECK(back.box().length(0) == doctest::Approx(direct.box().length(0)).epsilon(1e-14));
  for (std::size_t i = 0; i < 300; ++i) {
    CHECK(back.p().field("radius")[i] == direct.p().field("radius")[i]);
    for (int k = 0; k < 3; ++k) CHECK(back.p().x[i][k] == doctest::Approx(direct.p().x[i][k]).epsilon(1e-14));
  }
  CHECK(packing_fraction<3>(back.p(), back.box()) == doctest::Approx(0.5).epsilon(1e-9));
}
