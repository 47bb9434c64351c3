// FixedOrderProduct against the order it promises, written out as a plain
// loop here: every kernel this CPU runs (SSE2, AVX2, AVX-512) gives the loop's
// bits exactly, on every shape edge of its tiles, on blocks with strides and
// for each update; the error stays within the a-priori bound against long
// double; aliasing and shape errors are refused. And the model's effective
// weights, the products' main user, are the same bits under every kernel.
#include <diffeocert/src/fixed_order_product.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>

namespace diffeocert {
namespace {

std::vector<ProductKernel> Kernels() {
  std::vector<ProductKernel> out;
  for (ProductKernel k : {ProductKernel::kSse2, ProductKernel::kAvx2, ProductKernel::kAvx512})
    if (KernelSupported(k)) out.push_back(k);
  return out;
}

// The promised arithmetic: s = 0; s = s + a(i,k) b(k,j) in k's order; then C op s.
Eigen::MatrixXd Reference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C0,
                          ProductUpdate update) {
  Eigen::MatrixXd C = C0;
  for (Eigen::Index j = 0; j < B.cols(); ++j)
    for (Eigen::Index i = 0; i < A.rows(); ++i) {
      volatile double s = 0.0;  // volatile: no reassociation, no contraction
      for (Eigen::Index k = 0; k < A.cols(); ++k) {
        const double p = A(i, k) * B(k, j);
        s = s + p;
      }
      if (update == ProductUpdate::kAssign)
        C(i, j) = s;
      else if (update == ProductUpdate::kAdd)
        C(i, j) = C(i, j) + s;
      else
        C(i, j) = C(i, j) - s;
    }
  return C;
}

// Entries of mixed signs and magnitudes (2^-20 .. 2^20), so that the order of
// the sums shows in the last bits.
Eigen::MatrixXd Mixed(Eigen::Index rows, Eigen::Index cols, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> e(-20, 20);
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index i = 0; i < M.size(); ++i) M.data()[i] = std::ldexp(u(rng), e(rng));
  return M;
}

bool SameBits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())) == 0);
}

TEST(FixedOrderProductTest, EveryKernelGivesTheOrdersBitsOnEveryTileEdge) {
  const std::vector<ProductKernel> kernels = Kernels();
  ASSERT_FALSE(kernels.empty());
  for (ProductKernel k : kernels) std::printf("kernel %s runs here\n", KernelName(k));
  std::mt19937_64 rng(11);
  // Rows around the tiles (2, 4, 8 lanes; 2 or 3 vectors), columns around 4 and 8, K from 0.
  const int rows[] = {0, 1, 2, 3, 5, 7, 8, 9, 15, 16, 17, 23, 24, 25, 31, 47, 48, 49, 128, 130};
  const int cols[] = {0, 1, 3, 4, 5, 7, 8, 9, 17};
  const int depths[] = {0, 1, 2, 7, 64, 129};
  int checked = 0;
  for (int m : rows)
    for (int n : cols)
      for (int K : depths) {
        const Eigen::MatrixXd A = Mixed(m, K, rng), B = Mixed(K, n, rng), C0 = Mixed(m, n, rng);
        for (ProductUpdate update : {ProductUpdate::kAssign, ProductUpdate::kAdd, ProductUpdate::kSubtract}) {
          const Eigen::MatrixXd want = Reference(A, B, C0, update);
          for (ProductKernel k : kernels) {
            ScopedProductKernel use(k);
            Eigen::MatrixXd C = C0;
            FixedOrderProduct(A, B, C, update);
            ASSERT_TRUE(SameBits(C, want))
                << KernelName(k) << " m=" << m << " n=" << n << " K=" << K << " update=" << static_cast<int>(update);
            ++checked;
          }
        }
      }
  EXPECT_GE(checked, 3240);
}

TEST(FixedOrderProductTest, BlocksWithStridesAndTransposes) {
  std::mt19937_64 rng(12);
  const Eigen::MatrixXd big_a = Mixed(70, 90, rng), big_b = Mixed(90, 40, rng);
  Eigen::MatrixXd big_c = Mixed(80, 50, rng);
  const Eigen::MatrixXd c_before = big_c;
  const auto A = big_a.block(3, 5, 37, 61);
  const auto B = big_b.block(7, 2, 61, 13);
  const Eigen::MatrixXd want = Reference(A, B, big_c.block(9, 4, 37, 13), ProductUpdate::kSubtract);
  for (ProductKernel k : Kernels()) {
    ScopedProductKernel use(k);
    big_c = c_before;
    FixedOrderProduct(A, B, big_c.block(9, 4, 37, 13), ProductUpdate::kSubtract);
    EXPECT_TRUE(SameBits(big_c.block(9, 4, 37, 13), want)) << KernelName(k);
    // Nothing outside the block moved.
    Eigen::MatrixXd outside = big_c;
    outside.block(9, 4, 37, 13) = c_before.block(9, 4, 37, 13);
    EXPECT_TRUE(SameBits(outside, c_before)) << KernelName(k);
    // A transpose is copied to column-major storage first: the same arithmetic.
    const Eigen::MatrixXd At = A.transpose();
    Eigen::MatrixXd C(37, 13);
    FixedOrderProduct(At.transpose(), B, C);
    EXPECT_TRUE(SameBits(C, Reference(A, B, C, ProductUpdate::kAssign))) << KernelName(k);
  }
}

TEST(FixedOrderProductTest, ErrorWithinTheAPrioriBound) {
  // |fl(sum) - sum| <= gamma_K sum |a||b| (K products and K sums in double),
  // against long double (11 more bits; its own error is far below the bound).
  std::mt19937_64 rng(13);
  const int K = 300;
  const Eigen::MatrixXd A = Mixed(40, K, rng), B = Mixed(K, 20, rng);
  Eigen::MatrixXd C(40, 20);
  FixedOrderProduct(A, B, C);
  const long double u = 0x1p-53L, gamma = K * u / (1 - K * u);
  double worst = 0;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 20; ++j) {
      long double exact = 0, abs_sum = 0;
      for (int k = 0; k < K; ++k) {
        exact += static_cast<long double>(A(i, k)) * B(k, j);
        abs_sum += std::fabs(static_cast<long double>(A(i, k)) * B(k, j));
      }
      const long double err = std::fabs(C(i, j) - exact);
      EXPECT_LE(err, gamma * abs_sum) << i << "," << j;
      worst = std::max(worst, static_cast<double>(err / (u * abs_sum)));
    }
  EXPECT_GT(worst, 0.0);  // the sums do round: the comparison has teeth
}

TEST(FixedOrderProductTest, RefusesOverlapsAndMismatchedShapes) {
  Eigen::MatrixXd X = Eigen::MatrixXd::Random(64, 64);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(32, 32);
  // Corners of one matrix share no element: accepted (the block inverse of
  // src/cayley.h writes X's top-left corner from its bottom-left one).
  EXPECT_NO_THROW(FixedOrderProduct(X.bottomLeftCorner(32, 32), B, X.topLeftCorner(32, 32)));
  EXPECT_NO_THROW(FixedOrderProduct(X.topRightCorner(32, 32), B, X.bottomLeftCorner(32, 32)));
  EXPECT_NO_THROW(FixedOrderProduct(X.block(0, 0, 10, 32), B, X.block(10, 0, 10, 32)));
  // Shared elements: refused, whichever block starts first in memory.
  EXPECT_THROW(FixedOrderProduct(X.block(0, 0, 32, 32), B, X.block(31, 31, 32, 32)), std::invalid_argument);
  EXPECT_THROW(FixedOrderProduct(X.block(31, 31, 32, 32), B, X.block(0, 0, 32, 32)), std::invalid_argument);
  EXPECT_THROW(FixedOrderProduct(X.block(0, 0, 32, 32), B, X.block(0, 0, 32, 32)), std::invalid_argument);
  // Seen from a block that starts at row 40, a later block's full-height
  // columns wrap into its next columns: X(40..63, 1..3) are in both.
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(24, 64);
  EXPECT_THROW(FixedOrderProduct(A, X.block(0, 1, 64, 4), X.block(40, 0, 24, 4)), std::invalid_argument);
  EXPECT_NO_THROW(FixedOrderProduct(A, X.block(0, 1, 64, 4), X.block(40, 5, 24, 4)));
  EXPECT_NO_THROW(FixedOrderProduct(A, X.block(0, 1, 64, 1), X.block(40, 0, 24, 1)));  // column 0 only
  Eigen::MatrixXd C(32, 32);
  EXPECT_THROW(FixedOrderProduct(X.topLeftCorner(32, 31), B, C), std::invalid_argument);
  EXPECT_THROW(FixedOrderProduct(B, B, X.topLeftCorner(31, 32)), std::invalid_argument);
}

TEST(FixedOrderProductTest, ModelWeightsAreTheSameBitsUnderEveryKernel) {
  // tv_paper_size's effective weights (nearly all 128 x 128 products) and an
  // evaluation with them, made under each kernel this CPU runs: one set of bits.
  const std::vector<ProductKernel> kernels = Kernels();
  const PointBatch x = (PointBatch::Random(2, 500).array() * 0.5 + 0.5).matrix();
  PointBatch y_ref;
  Eigen::MatrixXd J_ref;
  {
    ScopedProductKernel use(ProductKernel::kSse2);
    BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"))->EvaluateWithJacobian(x, &y_ref, &J_ref);
  }
  if (kernels.size() == 1) GTEST_SKIP() << "this CPU runs the SSE2 kernel only: nothing to compare";
  for (ProductKernel k : kernels) {
    ScopedProductKernel use(k);
    PointBatch y;
    Eigen::MatrixXd J;
    BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"))->EvaluateWithJacobian(x, &y, &J);
    EXPECT_TRUE(y == y_ref) << KernelName(k);
    EXPECT_TRUE(J == J_ref) << KernelName(k);
  }
}

}  // namespace
}  // namespace diffeocert
