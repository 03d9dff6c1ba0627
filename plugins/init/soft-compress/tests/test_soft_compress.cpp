// soft-compress: reaches its target packing fraction with small overlaps (2D and 3D). Runs in a
// scratch working directory (report files).
#include "packing_helpers.hpp"

using namespace modmd;
using namespace packing_test;

TEST_CASE("soft-compress: reaches its target packing fraction with small overlaps") {
  for (int dim : {2, 3}) {
    const std::string toml = fmt::format(R"([system]
dimension = {}
seed = 3
[[init]]
plugin = "soft-compress"
count = 200
packing_fraction = {}
growth_step = 0.01
radii = [1.0, 1.4]
quiet = true
report = "sc{}.json"
[run]
steps = 0
)",
                                         dim, dim == 3 ? 0.58 : 0.78, dim);
    double phi, gap;
    if (dim == 3) {
      Loaded<3> l(toml);
      phi = packing_fraction<3>(l.p(), l.box());
      gap = min_relative_gap<3>(l.p(), l.box());
    } else {
      Loaded<2> l(toml);
      phi = packing_fraction<2>(l.p(), l.box());
      gap = min_relative_gap<2>(l.p(), l.box());
    }
    const auto r = read_report(fmt::format("sc{}.json", dim));
    INFO("D = " << dim << " gap " << gap);
    CHECK(phi == doctest::Approx(dim == 3 ? 0.58 : 0.78).epsilon(1e-9));
    CHECK(gap >= -1e-2);                 // overlaps below 1 % of the radius: relaxed, not jammed
    CHECK(r.at("max_overlap") <= 2e-2);  // in units of the mean radius
    CHECK(r.at("steps") < 2e6);          // relaxed before max_steps
  }
}
