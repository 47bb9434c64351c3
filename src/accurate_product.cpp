#include "src/accurate_product.h"

#include <cmath>

#include "src/error.h"

namespace diffeocert {

namespace {

constexpr double u = 0x1p-53;

double Gamma(double n) { return n * u / (1.0 - n * u); }
// stableNorm: the sum of squares must not underflow (entries below 2^-511) or overflow.
double NormUp(const Eigen::MatrixXd& m) { return m.stableNorm() * (1 + 1e-14) + 1e-300; }

// Bits per slice such that k * (2^bits + 1)^2 < 2^53.
int BitsFor(Eigen::Index k) {
  int lk = 0;
  while ((Eigen::Index{1} << lk) < k) ++lk;
  return (52 - lk) / 2;
}

// Error-free split (Rump's ExtractScalar with sigma = 2^(e + 54 - bits),
// 2^e <= max |a| < 2^(e+1) over the row, or the column): A1 = (A + sigma) - sigma
// entries are integers times 2^(e + 1 - bits) of magnitude <= 2^bits + 1, and
// A2 = A - A1 exactly. IEEE arithmetic (no -ffast-math) keeps (a + s) - s.
double SplitSigma(double mu, int bits) {
  if (mu == 0) return 0.0;
  return std::ldexp(1.0, std::ilogb(mu) + 54 - bits);
}

void SplitRows(const Eigen::MatrixXd& A, int bits, Eigen::MatrixXd* A1, Eigen::MatrixXd* A2) {
  Eigen::ArrayXd sigma = A.cwiseAbs().rowwise().maxCoeff().array();
  for (Eigen::Index i = 0; i < sigma.size(); ++i) sigma(i) = SplitSigma(sigma(i), bits);
  *A1 = ((A.array().colwise() + sigma).colwise() - sigma).matrix();
  *A2 = A - *A1;
}

void SplitCols(const Eigen::MatrixXd& B, int bits, Eigen::MatrixXd* B1, Eigen::MatrixXd* B2) {
  Eigen::ArrayXd sigma = B.cwiseAbs().colwise().maxCoeff().transpose().array();
  for (Eigen::Index i = 0; i < sigma.size(); ++i) sigma(i) = SplitSigma(sigma(i), bits);
  *B1 = ((B.array().rowwise() + sigma.transpose()).rowwise() - sigma.transpose()).matrix();
  *B2 = B - *B1;
}

}  // namespace

AccurateMatrix AccurateProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const int bits = BitsFor(A.cols());
  // The split is exact only for row / column maxima in [2^-900, 2^900] (or 0).
  // Beyond (a model with scales of 1e170, found by the safetensors fuzzer):
  // the plain product with the standard bound gamma_k |A| |B| (Higham 3.5),
  // plus the absolute floor that covers underflow (k * 2^-1074 per entry).
  const auto in_range = [](const Eigen::ArrayXd& mu) {
    for (Eigen::Index i = 0; i < mu.size(); ++i)
      if (!(mu(i) == 0.0 || (mu(i) > 0x1p-900 && mu(i) < 0x1p900))) return false;
    return true;
  };
  if (!in_range(A.cwiseAbs().rowwise().maxCoeff().array()) ||
      !in_range(B.cwiseAbs().colwise().maxCoeff().transpose().array())) {
    AccurateMatrix out;
    out.hi.noalias() = A * B;
    out.lo = Eigen::MatrixXd::Zero(A.rows(), B.cols());
    out.err = Gamma(static_cast<double>(A.cols()) + 2) * NormUp(A) * NormUp(B) * (1 + 1e-12) + 1e-300;
    return out;
  }
  Eigen::MatrixXd A1, A2, B1, B2;
  SplitRows(A, bits, &A1, &A2);
  SplitCols(B, bits, &B1, &B2);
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
