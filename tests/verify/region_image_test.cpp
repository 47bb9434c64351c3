// A cell's image against the ball (verify/region_image.cpp): exclusion
// against distances worked by hand, the velocity bound against a dense search
// over the image and the ball, the coverage shares against the area of a
// square cut by the unit circle (Simpson's rule).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/region_image_internal.h>

namespace diffeocert::verify::regions {
namespace {

EnumerationContext UnitBall() {
  EnumerationContext ctx;
  ctx.x0 = Eigen::Vector2d::Zero();
  ctx.center = Eigen::Vector2d::Zero();
  ctx.radius = 1;
  return ctx;
}

std::vector<Eigen::Vector2d> Box(double x0, double x1, double y0, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

TEST(RegionImage, ExclusionFromTheBallNeedsTheSpreadToo) {
  const EnumerationContext ctx = UnitBall();
  EXPECT_TRUE(ProvablyMissesBall(ctx, Box(1.5, 2, -0.25, 0.25), 0));
  EXPECT_TRUE(ProvablyMissesBall(ctx, Box(1.5, 2, -0.25, 0.25), 0.49));
  EXPECT_FALSE(ProvablyMissesBall(ctx, Box(1.5, 2, -0.25, 0.25), 0.51));  // within 1.01 of the centre
  EXPECT_FALSE(ProvablyMissesBall(ctx, Box(0.9, 1.4, -0.25, 0.25), 0));
  // A box whose corner is at distance sqrt(0.5) + 0.8 = 1.507 from the centre.
  EXPECT_TRUE(ProvablyMissesBall(ctx, Box(0.5 + 0.8 / std::sqrt(2.0), 3, 0.5 + 0.8 / std::sqrt(2.0), 3), 0.5));
  EXPECT_FALSE(ProvablyMissesBall(ctx, Box(0.5 + 0.8 / std::sqrt(2.0), 3, 0.5 + 0.8 / std::sqrt(2.0), 3), 0.51));
}

TEST(RegionImage, VelocityBoundsTheWorstPairOfImageAndGoal) {
  const EnumerationContext ctx = UnitBall();
  Eigen::Matrix2d G;
  G << 1.7, 0.4, -0.3, 0.6;
  const ProductBounds pb = BoundProduct({&G}, {0.0});
  const std::vector<Eigen::Vector2d> z = Box(0.2, 0.6, -0.2, 0.3);  // inside the ball
  CellGeometry geo;
  geo.spread = 0;
  geo.max_dist = 0;
  for (const auto& v : z) geo.max_dist = std::max(geo.max_dist, v.norm());
  geo.max_dist = std::min(geo.max_dist, ctx.radius);
  const double bound = VelocityBound(ctx, pb, geo, z);
  // Dense search: z over the box, z* over the circle.
  const Eigen::Matrix2d Gi = G.inverse();
  double worst = 0;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      const Eigen::Vector2d p(0.2 + 0.4 * i / 40, -0.2 + 0.5 * j / 40);
      for (int k = 0; k < 720; ++k) {
        const double a = 2 * M_PI * k / 720;
        worst = std::max(worst, (Gi * (Eigen::Vector2d(std::cos(a), std::sin(a)) - p)).norm());
      }
    }
  EXPECT_GE(bound, worst);
  EXPECT_LE(bound, (ctx.radius + geo.max_dist) / pb.sigma_min_lower * (1 + 1e-12));
  EXPECT_LE(bound, 2 * worst);  // not far above it
}

// Area of [0.5, 1.5] x [-0.5, 0.5] inside the unit disk: 1 * (sqrt(0.75) - 0.5)
// plus the integral of 2 sqrt(1 - x^2) over [sqrt(0.75), 1] (Simpson).
double SquareInUnitDisk() {
  const double a = std::sqrt(0.75), b = 1;
  const int n = 200000;
  double s = 0;
  for (int k = 0; k <= n; ++k) {
    const double x = a + (b - a) * k / n;
    const double f = 2 * std::sqrt(std::max(0.0, 1 - x * x));
    s += (k == 0 || k == n ? 1 : k % 2 ? 4 : 2) * f;
  }
  return (a - 0.5) + s * (b - a) / (3 * n);
}

TEST(RegionImage, CoverageSharesBracketTheAreaInTheBall) {
  const EnumerationContext ctx = UnitBall();
  Region g;
  g.cell.vertices = Box(0.5, 1.5, -0.5, 0.5);
  g.c = Eigen::Vector2d::Zero();  // the identity map: the image is the cell
  g.A = Eigen::Matrix2d::Identity();
  g.error = 1e-9;
  CellGeometry geo;
  geo.meets = true;
  geo.inside = false;
  const double inside = SquareInUnitDisk();
  const AreaShares s = CellAreaShares(ctx, g, geo);
  EXPECT_GE(s.in_ball, inside);
  EXPECT_GE(s.outside, 1 - inside);
  EXPECT_LE(s.in_ball, inside + 1e-6);  // error 1e-9 on a unit of boundary
  EXPECT_LE(s.outside, 1 - inside + 1e-6);
  geo.meets = false;
  const AreaShares missed = CellAreaShares(ctx, g, geo);
  EXPECT_EQ(missed.in_ball, 0.0);
  EXPECT_GE(missed.outside, 1.0);
  geo.meets = geo.inside = true;
  const AreaShares whole = CellAreaShares(ctx, g, geo);
  EXPECT_GE(whole.in_ball, 1.0);
  EXPECT_EQ(whole.outside, 0.0);
  // The spread of the image: the form's error plus rounding.
  EXPECT_GE(ImageSpread(ctx, g, 0, 1.6), 1e-9);
  EXPECT_LE(ImageSpread(ctx, g, 0, 1.6), 1.1e-9);
}

}  // namespace
}  // namespace diffeocert::verify::regions
