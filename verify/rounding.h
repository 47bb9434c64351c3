// Floating-point error bounds (Higham, "Accuracy and Stability of Numerical
// Algorithms", ch. 3) used to make certified bounds true bounds. All bounds
// assume IEEE-754 round-to-nearest; fused multiply-adds only remove roundings.
#pragma once

#include <cmath>
#include <limits>

namespace diffeocert::verify {

// Unit roundoff of double and of the x87 80-bit long double.
inline constexpr double kUnitRoundoff = 0x1p-53;
inline constexpr long double kUnitRoundoffLd = 0x1p-64L;

// gamma_n = n u / (1 - n u): |fl(x^T y) - x^T y| <= gamma_n |x|^T |y| for any
// summation order, so ||fl(A x) - A x||_2 <= gamma_n ||A||_F ||x||_2.
inline double Gamma(double n) { return n * kUnitRoundoff / (1.0 - n * kUnitRoundoff); }
inline long double GammaLd(long double n) { return n * kUnitRoundoffLd / (1.0L - n * kUnitRoundoffLd); }

// An upper bound of the exact value of a non-negative quantity computed with
// at most `ops` roundings (relative error <= gamma_ops), plus an absolute
// floor for underflow.
inline double RoundUp(double computed, int ops = 8) {
  return computed * (1.0 + 2.0 * Gamma(ops)) + std::numeric_limits<double>::denorm_min() * 4;
}
// A lower bound of the exact value of a non-negative quantity computed with at
// most `ops` roundings; never negative.
inline double RoundDown(double computed, int ops = 8) {
  const double v = computed * (1.0 - 2.0 * Gamma(ops));
  return v > 0 ? v : 0.0;
}

}  // namespace diffeocert::verify
