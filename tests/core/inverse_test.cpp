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

// Bit for bit: InverseFrom's g and G at its solutions (at_solution, mostly
// the Newton's by-products, G reused where a step kept the relu pattern) are
// EvaluateWithJacobian's at the returned points; asking for them changes no
// solution, and a column's solution does not depend on its batch.
TEST_P(InverseTest, WarmStartReportsGAndGAtItsSolutionsBitForBit) {
  const auto net = BiLipNet::Load(testing::TestVector(GetParam() + ".safetensors"));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int N = 300;
  PointBatch x(2, N);
  for (int i = 0; i < N; ++i) x.col(i) << u(rng), u(rng);
  PointBatch z;
  net->Evaluate(x, &z);
  // Starts near (one step), farther (several steps, other regions) and far
  // with one warm step allowed (cold fallbacks).
  int64_t fallbacks = 0;
  for (const double spread : {1e-7, 2e-2, 0.7}) {
    PointBatch start = x;
    for (int i = 0; i < N; ++i) start.col(i) += spread * Eigen::Vector2d(noise(rng), noise(rng));
    InverseOptions o;
    if (spread > 0.5) o.warm_start_iterations = 1;
    InverseStats plain_stats, stats;
    const PointBatch plain = net->InverseFrom(z, start, o, &plain_stats);
    StartEvaluation at_start;
    PointEvaluation at_solution;
    const PointBatch xs = net->InverseFrom(z, start, o, &stats, &at_start, &at_solution);
    ASSERT_TRUE(xs == plain) << GetParam() << " spread " << spread;
    EXPECT_EQ(stats.cold_fallbacks, plain_stats.cold_fallbacks);
    EXPECT_EQ(stats.mean_newton_iterations, plain_stats.mean_newton_iterations);
    fallbacks += stats.cold_fallbacks;
    PointBatch y, y0;
    Eigen::MatrixXd J, J0;
    net->EvaluateWithJacobian(xs, &y, &J);
    net->EvaluateWithJacobian(start, &y0, &J0);
    EXPECT_TRUE(at_solution.value == y) << GetParam() << " spread " << spread;
    EXPECT_TRUE(at_solution.jacobian == J) << GetParam() << " spread " << spread;
    EXPECT_TRUE(at_start.value == y0 && at_start.jacobian == J0) << GetParam() << " spread " << spread;
    EXPECT_LE(stats.max_relative_residual, 1e-12);
    if (spread < 1e-3) {
      ASSERT_EQ(stats.cold_fallbacks, 0);
      for (int i = 0; i < 40; ++i) {
        PointEvaluation one;
        const PointBatch xi =
            net->InverseFrom(PointBatch(z.col(i)), PointBatch(start.col(i)), {}, nullptr, nullptr, &one);
        EXPECT_TRUE(xi.col(0) == xs.col(i) && one.jacobian.col(0) == J.col(i)) << GetParam() << " column " << i;
      }
    }
  }
  EXPECT_GT(fallbacks, 0) << "the far starts should exercise the cold fallback";
}

// The trap of reusing the start's G: a solution a hair across a region
// boundary from its start's region. Solutions within ~1e-14 of a boundary
// (bisected between two points of different G), each started 1e-6 inside the
// neighbouring region: one Newton step lands on the solution, on either side
// of the boundary, and where it lands on the far side, G is not the start's.
TEST(InverseTest, WarmStartNeverReportsTheStartsJacobianAcrossARegionBoundary) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector2d> solutions, starts;
  while (solutions.size() < 200) {
    Eigen::Vector2d a(u(rng), u(rng)), b = a + 0.05 * Eigen::Vector2d(u(rng) - 0.5, u(rng) - 0.5);
    const Eigen::MatrixXd Ja = net->Jacobian(Eigen::VectorXd(a));
    if (net->Jacobian(Eigen::VectorXd(b)) == Ja) continue;
    for (int k = 0; k < 45; ++k) {
      const Eigen::Vector2d mid = 0.5 * (a + b);
      (net->Jacobian(Eigen::VectorXd(mid)) == Ja ? a : b) = mid;
    }
    solutions.push_back(a);
    starts.push_back(b + 1e-6 * (b - a).normalized());
  }
  const Eigen::Index N = static_cast<Eigen::Index>(solutions.size());
  PointBatch x(2, N), start(2, N), z;
  for (Eigen::Index i = 0; i < N; ++i) {
    x.col(i) = solutions[i];
    start.col(i) = starts[i];
  }
  net->Evaluate(x, &z);
  StartEvaluation at_start;
  PointEvaluation at_solution;
  InverseStats stats;
  const PointBatch xs = net->InverseFrom(z, start, {}, &stats, &at_start, &at_solution);
  PointBatch y;
  Eigen::MatrixXd J;
  net->EvaluateWithJacobian(xs, &y, &J);
  EXPECT_TRUE(at_solution.value == y);
  EXPECT_EQ(stats.cold_fallbacks, 0);
  int crossed = 0;
  for (Eigen::Index i = 0; i < N; ++i) {
    EXPECT_TRUE(at_solution.jacobian.col(i) == J.col(i)) << "column " << i;
    crossed += J.col(i) != at_start.jacobian.col(i);
  }
  EXPECT_GT(crossed, 10) << "steps that landed across the boundary (the case the pattern check is for)";
  std::printf("%d of %d one-step solutions landed across the region boundary\n", crossed, static_cast<int>(N));
}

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
