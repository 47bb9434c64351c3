// The Cayley map of the BiLipNet reference (bilipnet-reference.md), templated
// on the scalar so verification can recompute weights in extended precision.
#pragma once

#include <Eigen/Dense>

namespace diffeocert {

template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

// For W (m x n): if n > m, cayley(W) = cayley(W^T)^T; else with W = [G; H],
// Z = (G - G^T) + H^T H, cayley(W) = [(I+Z)^{-1}(I-Z); -2 H (I+Z)^{-1}].
// The result has orthonormal columns. I + Z is well conditioned for
// inversion: its symmetric part is I + H^T H >= I, so ||(I+Z)^{-1}|| <= 1.
template <typename Scalar>
MatrixX<Scalar> Cayley(const MatrixX<Scalar>& W) {
  const Eigen::Index m = W.rows(), n = W.cols();
  if (n > m) return Cayley<Scalar>(W.transpose()).transpose();
  // M = I + Z = I + (G - G^T) + H^T H.
  MatrixX<Scalar> M = W.topRows(n) - W.topRows(n).transpose();
  if (m > n) M.noalias() += W.bottomRows(m - n).transpose() * W.bottomRows(m - n);
  M.diagonal().array() += Scalar(1);
  // (I+Z)^{-1} (I-Z) = (I+Z)^{-1} (2I - (I+Z)) = 2 (I+Z)^{-1} - I: one
  // inverse and no second n x n product (the residual checks of verify/
  // bound the rounding of whatever is computed here).
  const MatrixX<Scalar> Mi = Eigen::PartialPivLU<MatrixX<Scalar>>(M).inverse();
  MatrixX<Scalar> out(m, n);
  out.topRows(n) = Scalar(2) * Mi;
  out.topRows(n).diagonal().array() -= Scalar(1);
  if (m > n) out.bottomRows(m - n).noalias() = Scalar(-2) * W.bottomRows(m - n) * Mi;
  return out;
}

// cayley((s / ||F||_F) F), the rescaled form every BiLipNet weight uses.
template <typename Scalar>
MatrixX<Scalar> ScaledCayley(const MatrixX<Scalar>& F, Scalar s) {
  const Scalar norm = F.norm();
  return Cayley<Scalar>(((s / norm) * F).eval());
}

}  // namespace diffeocert
