// The sampling pre-pass (verify/region_sampling.cpp) against an independent
// pass over the same 64 x 64 lattice: the forward map point by point and
// Eigen's SVD; the hints must be attained values (never above a proved bound).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/region_sampling_internal.h>
#include <diffeocert/verify/region_tiling_internal.h>

namespace diffeocert::verify::regions {
namespace {

TEST(RegionSampling, HintsAreTheLatticesAttainedValues) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const ReluBiLipNetEnclosure enclosure(*net);
  const Normalization n = geometry::CorridorScenario::ModelNormalization();
  const ModelDomain d = DomainInModel(geometry::ConvexHull(geometry::SafeSet::Corridor()), n);
  EnumerationContext ctx;
  ctx.net = net.get();
  ctx.w = &enclosure.weights();
  ctx.center = net->Evaluate(n.ToModel(Eigen::VectorXd(geometry::CorridorScenario::TrainingGoal())));
  ctx.radius = 0.5;
  RegionEnumerationResult::Sampled sampled;
  SampleHints(*net, d.cell, n, &ctx, &sampled);

  // The same lattice, one point at a time.
  Eigen::Vector2d lo = d.cell.vertices[0], hi = lo;
  for (const auto& v : d.cell.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  int points = 0, in_ball = 0;
  double smin = 1e300, smax = 0, smax_hull = 0, velocity = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const Eigen::Vector2d x = lo + Eigen::Vector2d((i + 0.5) / 64 * (hi - lo).x(), (j + 0.5) / 64 * (hi - lo).y());
      bool inside = true;
      for (size_t e = 0; e < d.cell.vertices.size(); ++e) {
        const Eigen::Vector2d a = d.cell.vertices[e], b = d.cell.vertices[(e + 1) % d.cell.vertices.size()];
        inside &= (b - a).x() * (x - a).y() - (b - a).y() * (x - a).x() >= 0;
      }
      if (!inside) continue;
      ++points;
      PointBatch y;
      Eigen::MatrixXd J;
      net->EvaluateWithJacobian(PointBatch(x), &y, &J);
      const Eigen::Matrix2d G = Eigen::Map<const Eigen::Matrix2d>(J.data());
      const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G, Eigen::ComputeFullU);
      smax_hull = std::max(smax_hull, svd.singularValues()(0));
      if ((y.col(0) - ctx.center).norm() >= ctx.radius) continue;
      ++in_ball;
      smax = std::max(smax, svd.singularValues()(0));
      smin = std::min(smin, svd.singularValues()(1));
      // The goal c + r u, u the direction G^{-1} stretches most.
      for (double sign : {1.0, -1.0})
        velocity = std::max(
            velocity,
            (G.inverse() * (ctx.center + sign * ctx.radius * svd.matrixU().col(1) - Eigen::Vector2d(y.col(0)))).norm());
    }
  ASSERT_GT(in_ball, 20);
  EXPECT_EQ(sampled.points, points);
  EXPECT_EQ(sampled.points_x_prime, in_ball);
  EXPECT_NEAR(sampled.sigma_min / smin, 1.0, 1e-12);
  EXPECT_NEAR(sampled.sigma_max / smax, 1.0, 1e-12);
  EXPECT_NEAR(sampled.sigma_max_hull / smax_hull, 1.0, 1e-12);
  EXPECT_NEAR(sampled.velocity / velocity, 1.0, 1e-9);
  EXPECT_EQ(ctx.sigma_min_hint, sampled.sigma_min);
  EXPECT_EQ(ctx.sigma_max_hint, sampled.sigma_max);
  EXPECT_EQ(ctx.sigma_max_hull_hint, sampled.sigma_max_hull);
  EXPECT_LT(ctx.velocity_hint, sampled.velocity);  // scaled down: attained, with room for rounding
  EXPECT_GT(ctx.velocity_hint, sampled.velocity * (1 - 2e-9));
}

}  // namespace
}  // namespace diffeocert::verify::regions
