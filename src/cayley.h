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
  const MatrixX<Scalar> G = W.topRows(n);
  const MatrixX<Scalar> H = W.bottomRows(m - n);
  const MatrixX<Scalar> I = MatrixX<Scalar>::Identity(n, n);
  const MatrixX<Scalar> Z = G - G.transpose() + H.transpose() * H;
  const Eigen::PartialPivLU<MatrixX<Scalar>> lu(I + Z);
  const MatrixX<Scalar> Zi = lu.inverse();
  MatrixX<Scalar> out(m, n);
  out.topRows(n) = Zi * (I - Z);
  if (m > n) out.bottomRows(m - n) = Scalar(-2) * H * Zi;
  return out;
}

// cayley((s / ||F||_F) F), the rescaled form every BiLipNet weight uses.
template <typename Scalar>
MatrixX<Scalar> ScaledCayley(const MatrixX<Scalar>& F, Scalar s) {
  const Scalar norm = F.norm();
  return Cayley<Scalar>(((s / norm) * F).eval());
}

}  // namespace diffeocert
