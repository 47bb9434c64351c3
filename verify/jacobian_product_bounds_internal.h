// Proved singular-value bounds of a linear region's Jacobian, the product of
// its layers' 2 x 2 Jacobians each known to within a bound (closed forms, Weyl).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace diffeocert::verify::regions {

// Singular values of a 2 x 2 matrix: (sqrt((a+d)^2+(c-b)^2) +- sqrt((a-d)^2+(b+c)^2)) / 2,
// the smaller one as |det| / sigma_max. No fma: in software (long double, or
// double without FMA instructions) it costs a hundred times a multiply.
template <typename T>
struct Sv2Result {
  T smax, smin;
  T smin_rel;  // relative error bound of smin in units of T's roundoff (smax: 8)
};
template <typename T>
Sv2Result<T> Sv2Full(T a, T b, T c, T d) {
  const T s1 = a + d, d1 = c - b, s2 = a - d, d2 = b + c;
  const T p = std::sqrt(s1 * s1 + d1 * d1), q = std::sqrt(s2 * s2 + d2 * d2);
  const T smax = (p + q) / 2;
  const T ad = a * d, bc = b * c, det = ad - bc;
  const T smin = smax > 0 ? std::abs(det) / smax : T(0);
  // det: 3 roundings on |ad| + |bc|; the division and smax: 10 more relative.
  const T rel = det != 0 ? 3 * (std::abs(ad) + std::abs(bc)) / std::abs(det) + 10 : std::numeric_limits<T>::infinity();
  return {smax, smin, rel};
}
template <typename T>
std::pair<T, T> Sv2(T a, T b, T c, T d) {
  const Sv2Result<T> r = Sv2Full(a, b, c, d);
  return {r.smax, r.smin};
}

// Proved singular-value bounds of the exact product of a region's layers,
// where layer k is `M[k]` (given, computed) with ||M_exact - M[k]||_F <= eps[k].
struct ProductBounds {
  double sigma_max_upper = 0, sigma_min_lower = 0;
  double sigma_max_lower = 0, sigma_min_upper = 0;  // the other sides (for witnesses of this pattern)
  double sigma_max = 0, sigma_min = 0;              // of the computed product
  double error = 0;                                 // ||G_exact - G||_2 bound (Weyl)
  Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
  // Per layer k (for first-order bounds of changed layers): |S_{k+1}|, |Q_k|,
  // their smallest singular values, and the Weyl terms |S_{k+1}| eps_k |Q_k|.
  std::vector<double> nS, nQ, sS_min, sQ_min, first;
  std::vector<Eigen::Matrix2d> S, Q;  // S_{k+1}, Q_k themselves (rounded to double)
  double higher = 0;                  // higher orders and rounding of the whole product
  double higher_any = 0;              // ... of any sub-product (factors below 1 counted as 1)
};

// G_exact = prod (M_k + D_k) = G + sum_k S_{k+1} D_k Q_k + (higher orders), with
// S_{k+1} = M_{D-1} ... M_{k+1} and Q_k = M_{k-1} ... M_0. Two bounds, the better
// one kept: Weyl, |sigma_i(G_exact) - sigma_i(G)| <= sum_k |S_{k+1}| eps_k |Q_k|;
// and relative, each term written as G (Q_k^{-1} M_k^{-1} D_k Q_k) or
// (S_{k+1} D_k M_k^{-1} S_{k+1}^{-1}) G, whichever of kappa(Q_k), kappa(S_{k+1}) is
// smaller, so that G_exact = (I + E_L) G (I + E_R) - E_L G E_R (+ higher orders)
// and sigma_min(G_exact) >= sigma_min(G) (1 - |E_L|)(1 - |E_R|) - |E_L| |E_R| sigma_max(G):
// tight for ill-conditioned G whose layers are well conditioned.
ProductBounds BoundProduct(const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps);

// A quick Weyl-only version of BoundProduct in double (Frobenius norms):
// looser, a screen for flip sets that cannot matter.
ProductBounds BoundProductFast(const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps);

}  // namespace diffeocert::verify::regions
