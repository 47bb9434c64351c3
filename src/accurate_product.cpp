#include <diffeocert/src/accurate_product.h>

#include <cmath>

#include <diffeocert/src/error.h>
#include <diffeocert/src/fixed_order_product.h>
#include <diffeocert/src/norm_bound.h>

namespace diffeocert {

namespace {

constexpr double u = 0x1p-53;

double Gamma(double n) { return n * u / (1.0 - n * u); }
double NormUp(const Eigen::MatrixXd& m) { return FrobeniusNormUpper(m); }

// The products run on the fixed-order kernels (the widest vectors, the same
// bits on every CPU); every bound below holds for any summation order.
Eigen::MatrixXd Product(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  Eigen::MatrixXd C(A.rows(), B.cols());
  FixedOrderProduct(A, B, C);
  return C;
}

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
  return AccurateProduct(A, Eigen::MatrixXd(), B, Eigen::MatrixXd());
}

AccurateMatrix AccurateProduct(const Eigen::MatrixXd& A, const Eigen::MatrixXd& A_lo, const Eigen::MatrixXd& B,
                               const Eigen::MatrixXd& B_lo) {
  DC_THROW_UNLESS(A.cols() == B.rows());
  DC_THROW_UNLESS(A_lo.size() == 0 || (A_lo.rows() == A.rows() && A_lo.cols() == A.cols()));
  DC_THROW_UNLESS(B_lo.size() == 0 || (B_lo.rows() == B.rows() && B_lo.cols() == B.cols()));
  const int bits = BitsFor(A.cols());
  const double k = static_cast<double>(A.cols());
  // The split is exact only for row / column maxima in [2^-900, 2^900] (or 0).
  // Beyond (a model with scales of 1e170, found by the safetensors fuzzer):
  // plain products with the standard bound gamma_k |A| |B| (Higham 3.5), plus
  // the absolute floor that covers underflow (k * 2^-1074 per entry).
  const auto in_range = [](const Eigen::ArrayXd& mu) {
    for (Eigen::Index i = 0; i < mu.size(); ++i)
      if (!(mu(i) == 0.0 || (mu(i) > 0x1p-900 && mu(i) < 0x1p900))) return false;
    return true;
  };
  if (!in_range(A.cwiseAbs().rowwise().maxCoeff().array()) ||
      !in_range(B.cwiseAbs().colwise().maxCoeff().transpose().array())) {
    // A B + A B_lo + A_lo (B + B_lo), the last factor's sum rounded once per entry.
    AccurateMatrix out;
    out.hi = Product(A, B);
    out.lo = Eigen::MatrixXd::Zero(A.rows(), B.cols());
    const double g = Gamma(k + 2);
    out.err = g * NormUp(A) * NormUp(B);
    if (B_lo.size()) {
      FixedOrderProduct(A, B_lo, out.lo, ProductUpdate::kAdd);
      out.err += g * NormUp(A) * NormUp(B_lo);
    }
    if (A_lo.size()) {
      const Eigen::MatrixXd Bs = B_lo.size() ? Eigen::MatrixXd(B + B_lo) : B;
      const Eigen::MatrixXd L2 = Product(A_lo, Bs);
      out.err += (g + u) * NormUp(A_lo) * NormUp(Bs) + u * (NormUp(out.lo) + NormUp(L2));
      out.lo += L2;
    }
    out.err = out.err * (1 + 1e-12) + 1e-300;
    return out;
  }
  Eigen::MatrixXd A1, A2, B1, B2;
  SplitRows(A, bits, &A1, &A2);
  SplitCols(B, bits, &B1, &B2);
  // (A + A_lo)(B + B_lo) = A1 B1 + (A + A_lo)(B2 + B_lo) + (A2 + A_lo) B1 exactly: the low
  // parts join the remainders, and each of the three sums rounds once per entry.
  double sum_err = 0;
  Eigen::MatrixXd A_full;
  if (A_lo.size()) {
    A_full = A + A_lo;
    A2 += A_lo;
  }
  const Eigen::MatrixXd& Af = A_lo.size() ? A_full : A;
  if (B_lo.size()) B2 += B_lo;
  const double n_af = NormUp(Af), n_b2 = NormUp(B2), n_a2 = NormUp(A2), n_b1 = NormUp(B1);
  if (A_lo.size()) sum_err += u * n_af * n_b2 * (1 + u) + u * n_a2 * n_b1;
  if (B_lo.size()) sum_err += u * n_af * n_b2;
  AccurateMatrix out;
  out.hi = Product(A1, B1);  // exact
  // Both remaining GEMMs are 2^-22 smaller than A B.
  const Eigen::MatrixXd T1 = Product(Af, B2), T2 = Product(A2, B1);
  out.lo = T1 + T2;
  out.err = (Gamma(k) * (n_af * n_b2 + n_a2 * n_b1) + u * (NormUp(T1) + NormUp(T2)) + sum_err) * (1 + 1e-12) + 1e-300;
  return out;
}

}  // namespace diffeocert
