// Exact distance between two convex polytopes given by their vertices (CGAL's
// Polytope_distance_d: a quadratic program solved in exact arithmetic, so cells that touch come
// out at distance exactly 0 up to the rounding of the vertex coordinates themselves).
// Kept in its own translation unit: CGAL is heavy to compile and runs only when a tiling is set up.
#include "tiling.hpp"

#include <CGAL/Gmpzf.h>
#include <CGAL/Homogeneous.h>
#include <CGAL/Polytope_distance_d.h>
#include <CGAL/Polytope_distance_d_traits_2.h>
#include <CGAL/Polytope_distance_d_traits_3.h>

namespace modmd::cells {

namespace {
using K = CGAL::Homogeneous<double>;
using ET = CGAL::Gmpzf;
}  // namespace

template <>
double polytope_distance<2>(const std::vector<Vec<2>>& a, const std::vector<Vec<2>>& b) {
  using Traits = CGAL::Polytope_distance_d_traits_2<K, ET, double>;
  std::vector<K::Point_2> P, Q;
  for (const auto& v : a) P.emplace_back(v[0], v[1]);
  for (const auto& v : b) Q.emplace_back(v[0], v[1]);
  CGAL::Polytope_distance_d<Traits> pd(P.begin(), P.end(), Q.begin(), Q.end());
  return std::sqrt(CGAL::to_double(pd.squared_distance_numerator()) /
                   CGAL::to_double(pd.squared_distance_denominator()));
}

template <>
double polytope_distance<3>(const std::vector<Vec<3>>& a, const std::vector<Vec<3>>& b) {
  using Traits = CGAL::Polytope_distance_d_traits_3<K, ET, double>;
  std::vector<K::Point_3> P, Q;
  for (const auto& v : a) P.emplace_back(v[0], v[1], v[2]);
  for (const auto& v : b) Q.emplace_back(v[0], v[1], v[2]);
  CGAL::Polytope_distance_d<Traits> pd(P.begin(), P.end(), Q.begin(), Q.end());
  return std::sqrt(CGAL::to_double(pd.squared_distance_numerator()) /
                   CGAL::to_double(pd.squared_distance_denominator()));
}

}  // namespace modmd::cells
