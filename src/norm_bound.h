// A true upper bound of a Frobenius (or vector 2-) norm, floating-point
// rounding included, for the error terms of certified bounds.
//
// `m.norm() * (1 + 1e-15)` is not one: the sum of N squares carries a
// relative error up to gamma_{N-1} in the worst case (and ~sqrt(N) u in
// practice: ~4e-15 for a 128 x 128 block), and squares below 2^-1022 lose
// digits or vanish. Here the sum's error is gamma_N (every term is >= 0, any
// summation order) and each square's underflow at most 2^-1075.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace diffeocert {

// sqrt(sum) raised to a true bound of the norm whose squares, `terms` of
// them, were summed (in any order) into `sum`: the sum's error is gamma_terms
// (every term is >= 0), each square's underflow at most 2^-1075, and the
// roundings of this line are covered by the final 8 u.
inline double NormUpperFromSquares(double sum, double terms) {
  constexpr double u = 0x1p-53;
  const double gamma = terms * u / (1 - terms * u);
  return std::sqrt(sum * (1 + 2 * gamma) + terms * 0x1p-1074) * (1 + 8 * u);
}

template <typename Derived>
double FrobeniusNormUpper(const Eigen::MatrixBase<Derived>& m) {
  if (m.size() == 0) return 0.0;
  const double terms = static_cast<double>(m.size());
  const double s = m.squaredNorm();
  if (std::isfinite(s) && s >= 0x1p-900) return NormUpperFromSquares(s, terms);
  if (!m.allFinite()) return std::numeric_limits<double>::infinity();  // inf or NaN entries
  const double largest = m.cwiseAbs().maxCoeff();
  if (largest == 0) return 0.0;
  // The squares overflowed, or underflowed enough for the floor to matter: the
  // same on the matrix scaled by a power of two (exact but for entries that
  // become subnormal, within the underflow term).
  const double scale = std::ldexp(1.0, std::ilogb(largest));
  const double r = NormUpperFromSquares((m.derived() / scale).squaredNorm(), terms) * scale;
  // A subnormal result of that product rounds (by at most half the least subnormal).
  return r < std::numeric_limits<double>::min() ? r + std::numeric_limits<double>::denorm_min() : r;
}

// NormUpperFromSquares for each entry of `sums` (+inf where the squares overflowed).
inline Eigen::VectorXd NormsUpperFromSquares(Eigen::VectorXd sums, double terms) {
  for (Eigen::Index k = 0; k < sums.size(); ++k)
    sums(k) = std::isfinite(sums(k)) ? NormUpperFromSquares(sums(k), terms) : std::numeric_limits<double>::infinity();
  return sums;
}

// The same bound for each column (a column whose squares overflow gets +inf).
template <typename Derived>
Eigen::VectorXd ColumnNormsUpper(const Eigen::MatrixBase<Derived>& m) {
  return NormsUpperFromSquares(m.colwise().squaredNorm().transpose(), static_cast<double>(m.rows()));
}

// Per column k, a bound of the norm of the stacked column [a_k; b_k].
template <typename A, typename B>
Eigen::VectorXd StackedColumnNormsUpper(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  // + 1: the sum of the two columns' sums.
  return NormsUpperFromSquares((a.colwise().squaredNorm() + b.colwise().squaredNorm()).transpose(),
                               static_cast<double>(a.rows() + b.rows()) + 1);
}

}  // namespace diffeocert
