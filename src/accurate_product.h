// Near-exact matrix products with ordinary double GEMMs (Ozaki, Ogita, Oishi,
// Rump, "Error-free transformations of matrix multiplication", 2012): split
// A = A1 + A2 and B = B1 + B2 exactly so that every partial sum of A1 B1 is an
// integer below 2^53 times a power of two fixed per output entry; then any
// GEMM (any order, FMA or not) computes A1 B1 exactly. The cross terms are
// 2^-22 smaller, so their a-priori rounding bounds are ~1e-21 relative
// instead of gamma_n ~ 1e-14. Used for effective weights that must be
// accurate (and, in verify/, to prove how accurate they are).
#pragma once

#include <Eigen/Core>

namespace diffeocert {

// The exact product lies in hi + lo +- err (Frobenius norm).
struct AccurateMatrix {
  Eigen::MatrixXd hi, lo;
  double err = 0;
  Eigen::MatrixXd Rounded() const { return hi + lo; }
};

AccurateMatrix AccurateProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

// (A + A_lo)(B + B_lo) for factors held as unevaluated sums (|A_lo| << |A|),
// at the cost of the product above: the low parts join the split's remainders
// (A2 + A_lo, B2 + B_lo) instead of costing GEMMs of their own. An empty low
// part (size 0) is zero.
AccurateMatrix AccurateProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& A_lo, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& B_lo);

}  // namespace diffeocert
