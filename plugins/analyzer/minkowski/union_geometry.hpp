// Exact Minkowski functionals of a union of equal balls (3D) or discs (2D) centred on a point
// set, in free space or in a box periodic along any subset of its axes (the union is then taken
// in the torus / cylinder), for many radii in one pass. Shared by the `minkowski` analyzer plugin
// and the `modmd minkowski` command; plain std types only, no modmd headers.
//
// Method (docs/minkowski.md): the Delaunay triangulation of the points (plus their periodic
// images within 2 R_max of the box, plus far-away dummy points that bound every cell) is
// computed once with CGAL. Within its Voronoi cell C_i the union coincides with ball i, so
//   V = sum_i |B_i ∩ C_i|,  A = sum_i |S_i ∩ C_i|,
//   H = A / R - 1/2 sum_{facets ij} theta_ij L_ij   (L_ij: length of the circle S_i ∩ S_j inside
//       the Voronoi facet, theta_ij = 2 asin(|x_i - x_j| / 2R) the angle between the normals),
// and every Voronoi cell is the signed sum of orthoschemes over the flags (vertex i, edge ij,
// triangle ijk, tetrahedron ijkl) of the triangulation, whose intersections with a ball have
// closed forms. The Euler characteristic is that of the alpha complex (nerve theorem; Edelsbrunner
// 1995), chi = #V - #E + #F - #T of the Delaunay simplices whose alpha value is <= R^2.
// In 2D: area, perimeter and chi the same way with flags (vertex, edge, triangle). Unequal radii
// radius_i + R (both dimensions): the power diagram instead of the Voronoi diagram.
#pragma once
#include <array>
#include <vector>

namespace modmd::minkowski {

struct Functionals3 {
  double volume = 0, area = 0, mean_curvature = 0, euler = 0;  // H = integral of (k1 + k2) / 2
};
struct Functionals2 {
  double area = 0, perimeter = 0, euler = 0;
};

// x: centres. L: box lengths (used only along periodic axes; periodic positions are wrapped).
// radii: any order, each >= 0. Returns one entry per radius, in the order given.
// Coincident centres are merged (the union does not change). Throws std::invalid_argument for
// non-finite input, negative radii or a periodic axis with L <= 0.
std::vector<Functionals3> union_of_balls(const std::vector<std::array<double, 3>>& x,
                                         const std::array<double, 3>& L,
                                         const std::array<bool, 3>& periodic,
                                         const std::vector<double>& radii);
// Balls of unequal radii radius_i + R (granular particles): the power diagram changes with R,
// so this builds one regular triangulation per radius (about one equal-radius pass per radius).
std::vector<Functionals3> union_of_balls_radii(const std::vector<std::array<double, 3>>& x,
                                               const std::vector<double>& radius, const std::array<double, 3>& L,
                                               const std::array<bool, 3>& periodic, const std::vector<double>& radii);
std::vector<Functionals2> union_of_discs(const std::vector<std::array<double, 2>>& x,
                                         const std::array<double, 2>& L,
                                         const std::array<bool, 2>& periodic,
                                         const std::vector<double>& radii);
// Discs of unequal radii radius_i + R: one 2D regular triangulation (power diagram) per radius.
std::vector<Functionals2> union_of_discs_radii(const std::vector<std::array<double, 2>>& x,
                                               const std::vector<double>& radius, const std::array<double, 2>& L,
                                               const std::array<bool, 2>& periodic, const std::vector<double>& radii);

// Single-grain values (conventions of docs/minkowski.md) and the Boolean model.
// mnu_ball(nu, R): V, A, H, chi of a ball; mnu_disc: area, perimeter, chi of a disc.
double mnu_ball(int nu, double R);
double mnu_disc(int nu, double R);
// phi_nu of the Boolean model of Poisson points of density rho (3D: nu = 0..3; 2D: nu = 0..2).
double boolean_phi3(int nu, double rho, double R);
double boolean_phi2(int nu, double rho, double R);
// Effective single-grain values Mbar_nu / M_nu(ball) from the measured densities (per unit
// volume) of the union: the inversion of the Boolean formulas. Returns NaN where undefined
// (1 - v <= 0).
std::array<double, 4> effective3(double rho, double R, double v, double a, double h, double x);
std::array<double, 3> effective2(double rho, double R, double v, double p, double x);
// Lens kernels k_nu(x) of the Gaussian approximation, x = s / 2R in [0, 1].
double lens_kernel3(int nu, double x);
double lens_kernel2(int nu, double x);
// Gaussian (two-point) approximation of Mbar_nu / M_nu(ball) (thesis eq. 4.14; docs/minkowski.md) from a tabulated
// g(r): bins of width dr starting at 0, g[b] the value on [b dr, (b+1) dr); h = g - 1 is taken
// as 0 beyond the table. 3D: 1 - 2 pi rho int_0^2R s^2 k_nu(s/2R) h(s) ds;
// 2D: 1 - pi rho int_0^2R s k_nu(s/2R) h(s) ds.
double gaussian_ratio(int D, int nu, double rho, double R, const std::vector<double>& g, double dr);

}  // namespace modmd::minkowski
