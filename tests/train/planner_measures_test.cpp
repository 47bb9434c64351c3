// Path quality against closed forms: a linear map (straight paths, constant
// speed: both ratios 1) and the paper's Example 1 shear map, whose inverse
// and Jacobian are exact, on a convex safe set (geodesic = straight segment).
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/train/path_quality.h>

namespace diffeocert::train {
namespace {

using geometry::Point2;
using geometry::SafeSet;

SafeSet Square(double h) {
  geometry::PolygonWithHoles p;
  p.outer.vertices = {Point2(-h, -h), Point2(h, -h), Point2(h, h), Point2(-h, h)};
  return SafeSet::FromPolygons({p}, "square");
}

// g(x) = A x with a fixed invertible A.
class LinearMap final : public DiffeoMap {
 public:
  explicit LinearMap(const Eigen::Matrix2d& A) : A_(A) {}
  int dim() const override { return 2; }
  std::string kind() const override { return "linear"; }
  bool is_piecewise_affine() const override { return true; }
  std::optional<StructuralBounds> structural_bounds() const override { return std::nullopt; }
  void Evaluate(const PointBatch& x, PointBatch* y) const override { *y = A_ * x; }
  void EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* J) const override {
    *y = A_ * x;
    J->resize(4, x.cols());
    for (Eigen::Index i = 0; i < x.cols(); ++i) J->col(i) = Eigen::Map<const Eigen::Vector4d>(A_.data());
  }
  PointBatch Inverse(const PointBatch& z, const InverseOptions&, InverseStats*) const override {
    return A_.partialPivLu().solve(z);
  }
  using DiffeoMap::Evaluate;

 private:
  Eigen::Matrix2d A_;
};

TEST(PathQualityTest, LinearMapGivesStraightConstantSpeedPaths) {
  const SafeSet set = Square(1.0);
  Eigen::Matrix2d A;
  A << 2.0, 0.3, -0.1, 0.5;
  const LinearMap g(A);
  PathQualityOptions o;
  o.grid_step = 0.5;
  o.wall_margin = 0.1;
  const PathQuality q = MeasurePathQuality(g, set, Normalization::Identity(2), Eigen::Vector2d::Zero(), 1e9, o);
  EXPECT_EQ(q.candidates, 16);
  EXPECT_EQ(q.points, 16);
  EXPECT_EQ(q.pairs, 120);
  EXPECT_NEAR(q.length_ratio_median, 1.0, 1e-12);
  EXPECT_NEAR(q.length_ratio_max, 1.0, 1e-12);
  EXPECT_NEAR(q.speed_ratio_max, 1.0, 1e-12);
  // A small ball keeps only the points whose images are inside it.
  const PathQuality small = MeasurePathQuality(g, set, Normalization::Identity(2), Eigen::Vector2d::Zero(), 0.6, o);
  int inside = 0;
  for (double x : {-0.75, -0.25, 0.25, 0.75})
    for (double y : {-0.75, -0.25, 0.25, 0.75}) inside += (A * Eigen::Vector2d(x, y)).norm() < 0.6;
  EXPECT_EQ(small.points, inside);
  EXPECT_EQ(small.pairs, inside * (inside - 1) / 2);
}

TEST(PathQualityTest, ShearMapMatchesItsClosedForm) {
  const SafeSet set = Square(1.0);
  const ShearMap g;
  PathQualityOptions o;
  o.grid_step = 0.5;
  o.wall_margin = 0.1;
  const PathQuality q = MeasurePathQuality(g, set, Normalization::Identity(2), Eigen::Vector2d::Zero(), 1e9, o);
  ASSERT_EQ(q.pairs, 120);
  // Independently: x(s) = g^{-1}(z_a + s dz) in closed form (x1 = z1,
  // x2 = z2 - phi(z1)), length by a fine polyline, speed |dx/ds| =
  // |(dz1, dz2 - phi'(x1) dz1)| at the measure's sample positions.
  std::vector<Eigen::Vector2d> pts;
  for (double x : {-0.75, -0.25, 0.25, 0.75})
    for (double y : {-0.75, -0.25, 0.25, 0.75}) pts.emplace_back(x, y);
  auto image = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(x[0], ShearMap::Phi(x[0]) + x[1]); };
  std::vector<double> length_ratio, speed_ratio;
  for (size_t a = 0; a < pts.size(); ++a)
    for (size_t b = a + 1; b < pts.size(); ++b) {
      const Eigen::Vector2d za = image(pts[a]), dz = image(pts[b]) - za;
      auto at = [&](double s) {
        const Eigen::Vector2d z = za + s * dz;
        return Eigen::Vector2d(z[0], z[1] - ShearMap::Phi(z[0]));
      };
      double length = 0;
      const int fine = 20000;
      for (int k = 1; k <= fine; ++k) length += (at(double(k) / fine) - at(double(k - 1) / fine)).norm();
      length_ratio.push_back(length / (pts[b] - pts[a]).norm());
      std::vector<double> speed;
      for (int k = 0; k < o.samples; ++k) {
        const double x1 = at(double(k) / (o.samples - 1))[0];
        speed.push_back(Eigen::Vector2d(dz[0], dz[1] - ShearMap::PhiPrime(x1) * dz[0]).norm());
      }
      speed_ratio.push_back(*std::max_element(speed.begin(), speed.end()) / Quantile(speed, 0.5));
    }
  // The measure's polyline has 128 points: its length is a little short.
  EXPECT_NEAR(q.length_ratio_median, Quantile(length_ratio, 0.5), 2e-3);
  EXPECT_NEAR(q.length_ratio_p95, Quantile(length_ratio, 0.95), 2e-3);
  EXPECT_LE(q.length_ratio_max, Quantile(length_ratio, 1.0) + 1e-12);
  EXPECT_NEAR(q.speed_ratio_median, Quantile(speed_ratio, 0.5), 1e-9);
  EXPECT_NEAR(q.speed_ratio_p95, Quantile(speed_ratio, 0.95), 1e-9);
  EXPECT_GT(q.length_ratio_p95, 1.05);  // the shear really bends the paths
  EXPECT_LT(q.max_inverse_residual, 1e-12);
}

TEST(PathQualityTest, QuantileIsNearestRank) {
  EXPECT_EQ(Quantile({}, 0.5), 0);
  EXPECT_EQ(Quantile({3, 1, 2}, 0.5), 2);
  EXPECT_EQ(Quantile({4, 1, 3, 2}, 0.5), 2);
  EXPECT_EQ(Quantile({4, 1, 3, 2}, 0.95), 4);
  EXPECT_EQ(Quantile({4, 1, 3, 2}, 0.0), 1);
}

}  // namespace
}  // namespace diffeocert::train
