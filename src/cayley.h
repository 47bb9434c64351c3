// The Cayley map of the BiLipNet reference (bilipnet-reference.md), templated
// on the scalar so verification can recompute weights in extended precision.
// The forward engine (src/bilipnet.cpp) and the trainer (train/) both build
// their weights through ScaledCayleyFactors, so their weights are identical.
#pragma once

#include <Eigen/Dense>
#include <type_traits>

#include <diffeocert/src/fixed_order_product.h>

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
  MatrixX<Scalar> C;        // cayley(W), W's shape
  bool transposed = false;  // W was wide: the fields below are of W^T
  MatrixX<Scalar> Zi;       // (I + Z)^{-1}, k x k (k = the short side)
  MatrixX<Scalar> H;        // lower block of the tall matrix
};

namespace cayley_detail {

// C = [C +-] A B. In double, the fixed-order kernels (src/fixed_order_product.h):
// the weights are nearly all 128 x 128 products, which then run at the CPU's
// widest vectors with the same bits on every CPU; other scalars (the long
// double and quadruple references of the tests and the soundness campaign)
// through Eigen.
template <typename Scalar, typename DerivedA, typename DerivedB, typename DerivedC>
void Multiply(const DerivedA& A, const DerivedB& B, DerivedC&& C, ProductUpdate update = ProductUpdate::kAssign) {
  if constexpr (std::is_same_v<Scalar, double>) {
    FixedOrderProduct(A, B, C, update);
  } else if (update == ProductUpdate::kAssign) {
    C.noalias() = A * B;
  } else if (update == ProductUpdate::kAdd) {
    C.noalias() += A * B;
  } else {
    C.noalias() -= A * B;
  }
}

// X = M^{-1} for M whose symmetric part is >= I (M = I + Z below), by 2 x 2
// blocks without pivoting. Every leading block A and every Schur complement
// S = D - C A^{-1} B of such an M has a symmetric part >= I too (for
// v = (-A^{-1} B x, x): x^T S x = v^T M v >= |v|^2 >= |x|^2), so every
// inverse met has norm <= 1 and pivoting is not needed for stability; the
// work is in matrix products, about 2x faster than an LU inverse at n = 128
// (the residual checks of verify/ bound the rounding of whatever is computed).
template <typename Scalar>
void InvertAccretive(const Eigen::Ref<const MatrixX<Scalar>>& M, Eigen::Ref<MatrixX<Scalar>> X) {
  const Eigen::Index n = M.rows();
  if (n <= 16) {
    X = Eigen::PartialPivLU<MatrixX<Scalar>>(M).inverse();
    return;
  }
  const Eigen::Index h = n / 2, k = n - h;
  auto Xa = X.topLeftCorner(h, h), Xb = X.topRightCorner(h, k);
  auto Xc = X.bottomLeftCorner(k, h), Xd = X.bottomRightCorner(k, k);
  const auto B = M.topRightCorner(h, k), C = M.bottomLeftCorner(k, h);
  InvertAccretive<Scalar>(M.topLeftCorner(h, h), Xa);  // A^{-1}
  MatrixX<Scalar> CAi(k, h);
  Multiply<Scalar>(C, Xa, CAi);
  MatrixX<Scalar> S = M.bottomRightCorner(k, k);
  Multiply<Scalar>(CAi, B, S, ProductUpdate::kSubtract);
  InvertAccretive<Scalar>(S, Xd);  // S^{-1}
  MatrixX<Scalar> AiB(h, k);
  Multiply<Scalar>(Xa, B, AiB);
  Multiply<Scalar>(Xd, CAi, Xc);
  Xc = -Xc;  // -S^{-1} C A^{-1}
  Multiply<Scalar>(AiB, Xd, Xb);
  Xb = -Xb;                                                 // -A^{-1} B S^{-1}
  Multiply<Scalar>(AiB, Xc, Xa, ProductUpdate::kSubtract);  // A^{-1} + A^{-1} B S^{-1} C A^{-1}
}

}  // namespace cayley_detail

template <typename Scalar>
CayleyFactors<Scalar> CayleyWithFactors(const MatrixX<Scalar>& W_in) {
  CayleyFactors<Scalar> f;
  f.transposed = W_in.cols() > W_in.rows();
  MatrixX<Scalar> W_transposed;
  if (f.transposed) W_transposed = W_in.transpose();
  const MatrixX<Scalar>& W = f.transposed ? W_transposed : W_in;
  const Eigen::Index m = W.rows(), n = W.cols();
  f.H = W.bottomRows(m - n);
  // M = I + Z = I + (G - G^T) + H^T H. H^T H is exactly symmetric either way:
  // in double a whole product (entries (i, j) and (j, i) sum the same
  // products in the same order; twice the flops at the widest vectors is
  // faster than Eigen's SSE2 rank update), otherwise a symmetric rank update.
  MatrixX<Scalar> M = W.topRows(n) - W.topRows(n).transpose();
  if (m > n) {
    MatrixX<Scalar> Y(n, n);
    if constexpr (std::is_same_v<Scalar, double>) {
      const MatrixX<Scalar> Ht = f.H.transpose();
      FixedOrderProduct(Ht, f.H, Y);
    } else {
      Y.setZero();
      Y.template selfadjointView<Eigen::Lower>().rankUpdate(f.H.transpose());
      for (Eigen::Index c = 1; c < n; ++c) Y.col(c).head(c) = Y.row(c).head(c).transpose();
    }
    M += Y;
  }
  M.diagonal().array() += Scalar(1);
  f.Zi.resize(n, n);
  cayley_detail::InvertAccretive<Scalar>(M, f.Zi);
  // (I+Z)^{-1} (I-Z) = (I+Z)^{-1} (2I - (I+Z)) = 2 (I+Z)^{-1} - I: one
  // inverse and no second n x n product (the residual checks of verify/
  // bound the rounding of whatever is computed here).
  MatrixX<Scalar> out(m, n);
  out.topRows(n) = Scalar(2) * f.Zi;
  out.topRows(n).diagonal().array() -= Scalar(1);
  if (m > n) {
    cayley_detail::Multiply<Scalar>(f.H, f.Zi, out.bottomRows(m - n));
    out.bottomRows(m - n) *= Scalar(-2);  // exact: a power of two
  }
  if (f.transposed)
    f.C = out.transpose();
  else
    f.C = std::move(out);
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
