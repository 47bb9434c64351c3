// The Cayley map of the BiLipNet reference (bilipnet-reference.md), templated
// on the scalar so verification can recompute weights in extended precision.
// The forward engine (src/bilipnet.cpp) and the trainer (train/) both build
// their weights through ScaledCayleyFactors, so their weights are identical.
#pragma once

#include <Eigen/Dense>

namespace diffeocert {

template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;

// cayley(W) with what its reverse mode needs. For W (m x n): if n > m,
// cayley(W) = cayley(W^T)^T ("transposed"); else with W = [G; H] (tall),
// Z = (G - G^T) + H^T H, cayley(W) = [(I+Z)^{-1}(I-Z); -2 H (I+Z)^{-1}].
// The result has orthonormal columns (rows if wide). I + Z is well
// conditioned: its symmetric part is I + H^T H >= I, so ||(I+Z)^{-1}|| <= 1.
template <typename Scalar>
struct CayleyFactors {
  MatrixX<Scalar> C;      // cayley(W), W's shape
  bool transposed = false;  // W was wide: the fields below are of W^T
  MatrixX<Scalar> Zi;     // (I + Z)^{-1}, k x k (k = the short side)
  MatrixX<Scalar> H;      // lower block of the tall matrix
};

template <typename Scalar>
CayleyFactors<Scalar> CayleyWithFactors(const MatrixX<Scalar>& W_in) {
  CayleyFactors<Scalar> f;
  f.transposed = W_in.cols() > W_in.rows();
  const MatrixX<Scalar> W = f.transposed ? MatrixX<Scalar>(W_in.transpose()) : W_in;
  const Eigen::Index m = W.rows(), n = W.cols();
  f.H = W.bottomRows(m - n);
  // M = I + Z = I + (G - G^T) + H^T H.
  MatrixX<Scalar> M = W.topRows(n) - W.topRows(n).transpose();
  if (m > n) M.noalias() += f.H.transpose() * f.H;
  M.diagonal().array() += Scalar(1);
  f.Zi = Eigen::PartialPivLU<MatrixX<Scalar>>(M).inverse();
  // (I+Z)^{-1} (I-Z) = (I+Z)^{-1} (2I - (I+Z)) = 2 (I+Z)^{-1} - I: one
  // inverse and no second n x n product (the residual checks of verify/
  // bound the rounding of whatever is computed here).
  MatrixX<Scalar> out(m, n);
  out.topRows(n) = Scalar(2) * f.Zi;
  out.topRows(n).diagonal().array() -= Scalar(1);
  if (m > n) out.bottomRows(m - n).noalias() = Scalar(-2) * f.H * f.Zi;
  if (f.transposed) f.C = out.transpose();
  else f.C = std::move(out);
  return f;
}

template <typename Scalar>
MatrixX<Scalar> Cayley(const MatrixX<Scalar>& W) {
  return CayleyWithFactors<Scalar>(W).C;
}

// cayley((s / ||F||_F) F), the rescaled form every BiLipNet weight uses.
template <typename Scalar>
CayleyFactors<Scalar> ScaledCayleyWithFactors(const MatrixX<Scalar>& F, Scalar s) {
  const Scalar norm = F.norm();
  return CayleyWithFactors<Scalar>(((s / norm) * F).eval());
}

template <typename Scalar>
MatrixX<Scalar> ScaledCayley(const MatrixX<Scalar>& F, Scalar s) {
  return ScaledCayleyWithFactors<Scalar>(F, s).C;
}

}  // namespace diffeocert
