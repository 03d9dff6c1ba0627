#pragma once
// The modified Benedict-Webb-Rubin equation of state of the full (untruncated) Lennard-Jones fluid
// by J. K. Johnson, J. A. Zollweg and K. E. Gubbins, Mol. Phys. 78, 591-618 (1993),
// doi:10.1080/00268979300100411: Eqs. (5)-(7) with the 32 parameters x_1 ... x_32 of their
// Table 10 and gamma = 3. Reduced units (k_B = eps = sigma = 1). Coded here, independently of
// modmd, as the reference of the equation-of-state tests.
#include <array>
#include <cmath>

namespace jzg {
inline constexpr std::array<double, 33> x = {0.0,  // 1-based as in the paper
    0.8623085097507421,     2.976218765822098,   -8.402230115796038,  0.1054136629203555,
    -0.8564583828174598,    1.582759470107601,   0.7639421948305453,  1.753173414312048,
    2.798291772190376e3,    -4.8394220260857657e-2, 0.9963265197721935, -3.698000291272493e1,
    2.084012299434647e1,    8.305402124717285e1, -9.574799715203068e2, -1.477746229234994e2,
    6.398607852471505e1,    1.603993673294834e1, 6.805916615864377e1, -2.791293578795945e3,
    -6.245128304568454,     -8.116836104958410e3, 1.488735559561229e1, -1.059346754655084e4,
    -1.131607632802822e2,   -8.867771540418822e3, -3.986982844450543e1, -4.689270299917261e3,
    2.593535277438717e2,    -2.694523589434903e3, -7.218487631550215e2, 1.721802063863269e2};
inline constexpr double gamma = 3.0;

// P = rho T + sum_{i=1}^{8} a_i rho^{i+1} + F sum_{i=1}^{6} b_i rho^{2i+1},  F = exp(-gamma rho^2)
inline double pressure(double rho, double T) {
  const double a[9] = {0,
                       x[1] * T + x[2] * std::sqrt(T) + x[3] + x[4] / T + x[5] / (T * T),
                       x[6] * T + x[7] + x[8] / T + x[9] / (T * T),
                       x[10] * T + x[11] + x[12] / T,
                       x[13],
                       x[14] / T + x[15] / (T * T),
                       x[16] / T,
                       x[17] / T + x[18] / (T * T),
                       x[19] / (T * T)};
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T;
  const double b[7] = {0,
                       x[20] / T2 + x[21] / T3,
                       x[22] / T2 + x[23] / T4,
                       x[24] / T2 + x[25] / T3,
                       x[26] / T2 + x[27] / T4,
                       x[28] / T2 + x[29] / T3,
                       x[30] / T2 + x[31] / T3 + x[32] / T4};
  const double F = std::exp(-gamma * rho * rho);
  double p = rho * T;
  for (int i = 1; i <= 8; ++i) p += a[i] * std::pow(rho, i + 1);
  for (int i = 1; i <= 6; ++i) p += F * b[i] * std::pow(rho, 2 * i + 1);
  return p;
}
}  // namespace jzg
