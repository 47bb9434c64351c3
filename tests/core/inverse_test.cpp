// g^{-1}: splitting warm start + exact finish, against g itself and against
// the shear map's closed-form inverse.
#include <gtest/gtest.h>

#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert {
namespace {

class InverseTest : public ::testing::TestWithParam<std::string> {};

TEST_P(InverseTest, TenThousandPointsOfTheUnitBoxInvertToTheResidualBound) {
  const auto net = BiLipNet::Load(testing::TestVector(GetParam() + ".safetensors"));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int N = 10000;
  PointBatch x(2, N);
  for (int i = 0; i < N; ++i) x.col(i) << u(rng), u(rng);
  PointBatch z, gx;
  net->Evaluate(x, &z);
  InverseStats stats;
  const PointBatch x_inv = net->Inverse(z, InverseOptions{}, &stats);
  net->Evaluate(x_inv, &gx);
  double worst = 0, worst_x = 0;
  for (int i = 0; i < N; ++i) {
    worst = std::max(worst, (gx.col(i) - z.col(i)).norm() / std::max(1.0, z.col(i).norm()));
    worst_x = std::max(worst_x, (x_inv.col(i) - x.col(i)).norm());
  }
  EXPECT_LE(worst, 1e-10) << GetParam();
  EXPECT_EQ(stats.unconverged, 0);
  EXPECT_DOUBLE_EQ(stats.max_relative_residual, worst);
  // g^{-1} is 1/mu_g-Lipschitz, so the preimage error is at most residual / mu_g.
  EXPECT_LE(worst_x, worst * std::max(1.0, z.norm()) / net->structural_bounds()->mu + 1e-12);
  EXPECT_EQ(stats.points, N);
}

INSTANTIATE_TEST_SUITE_P(AllModels, InverseTest,
                         ::testing::Values("tv_small", "tv_lognu", "tv_uneven", "tv_paper_size"));

TEST(InverseTest, SplittingAloneConvergesAsTheReferenceDoes) {
  // With no Newton finish, 500 splitting iterations (the reference's setting)
  // must already approach the solution: the warm start is a real solver.
  const auto net = BiLipNet::Load(testing::TestVector("tv_lognu.safetensors"));
  const PointBatch x = (PointBatch::Random(2, 200).array() + 1.0) / 2.0;
  PointBatch z, gx;
  net->Evaluate(x, &z);
  InverseOptions options;
  options.splitting_iterations = 500;
  options.newton_iterations = 0;
  const PointBatch x_inv = net->Inverse(z, options);
  net->Evaluate(x_inv, &gx);
  EXPECT_LT((gx - z).cwiseAbs().maxCoeff(), 1e-12);
  options.splitting_iterations = 10;
  net->Evaluate(net->Inverse(z, options), &gx);
  EXPECT_GT((gx - z).cwiseAbs().maxCoeff(), 1e-6);  // and 10 iterations do not
}

TEST(ShearMapTest, ClosedFormInverseIsExact) {
  ShearMap g;
  const PointBatch x = PointBatch::Random(2, 1000) * 2.0;
  PointBatch z;
  g.Evaluate(x, &z);
  InverseStats stats;
  const PointBatch x_inv = g.Inverse(z, {}, &stats);
  // x1 is copied; x2 = (phi(x1) + x2) - phi(x1) loses at most one rounding of the sum.
  EXPECT_EQ(x_inv.row(0), x.row(0));
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    EXPECT_NEAR(x_inv(1, i), x(1, i), 4e-16 * (std::abs(z(1, i)) + std::abs(x(1, i))));
  EXPECT_LE(stats.max_relative_residual, 1e-15);
}

}  // namespace
}  // namespace diffeocert
