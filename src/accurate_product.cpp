#include "src/accurate_product.h"

#include <cmath>

#include "src/error.h"

namespace diffeocert {

namespace {

constexpr double u = 0x1p-53;

double Gamma(double n) { return n * u / (1.0 - n * u); }
double NormUp(const Eigen::MatrixXd& m) { return m.norm() * (1 + 1e-14) + 1e-300; }

// Bits per slice such that k * (2^bits + 1)^2 < 2^53.
int BitsFor(Eigen::Index k) {
  int lk = 0;
  while ((Eigen::Index{1} << lk) < k) ++lk;
  return (52 - lk) / 2;
}

// Row-wise error-free split (Rump's ExtractScalar with sigma = 2^(e + 54 - bits),
// 2^e <= max_j |a_ij| < 2^(e+1)): A1 entries are integers times 2^(e + 1 - bits)
// of magnitude <= 2^bits + 1, and A2 = A - A1 exactly.
void SplitRows(const Eigen::MatrixXd& A, int bits, Eigen::MatrixXd* A1, Eigen::MatrixXd* A2) {
  A1->resize(A.rows(), A.cols());
  A2->resize(A.rows(), A.cols());
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double mu = A.row(i).cwiseAbs().maxCoeff();
    if (mu == 0) {
      A1->row(i).setZero();
      A2->row(i).setZero();
      continue;
    }
    if (!(mu > 0x1p-900 && mu < 0x1p900)) ThrowInternal("matrix entry magnitude outside the range of the exact split");
    const volatile double sigma = std::ldexp(1.0, std::ilogb(mu) + 54 - bits);
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      const volatile double t = sigma + A(i, j);  // volatile: keep (sigma + a) - sigma
      const double q = t - sigma;
      (*A1)(i, j) = q;
      (*A2)(i, j) = A(i, j) - q;
    }
  }
}

}  // namespace

AccurateMatrix AccurateProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const int bits = BitsFor(A.cols());
  Eigen::MatrixXd A1, A2, B1t, B2t;
  SplitRows(A, bits, &A1, &A2);
  SplitRows(B.transpose(), bits, &B1t, &B2t);  // columns of B
  const Eigen::MatrixXd B1 = B1t.transpose(), B2 = B2t.transpose();
  AccurateMatrix out;
  out.hi.noalias() = A1 * B1;  // exact
  // A B - A1 B1 = A B2 + A2 B1: two more GEMMs, both 2^-22 smaller than A B.
  const Eigen::MatrixXd T1 = A * B2, T2 = A2 * B1;
  out.lo = T1 + T2;
  const double k = static_cast<double>(A.cols());
  out.err = (Gamma(k) * (NormUp(A) * NormUp(B2) + NormUp(A2) * NormUp(B1)) + u * (NormUp(T1) + NormUp(T2))) *
                (1 + 1e-12) + 1e-300;
  return out;
}

}  // namespace diffeocert
