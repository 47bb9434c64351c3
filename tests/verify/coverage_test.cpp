// Coverage against closed forms: the shear map preserves area (det G = 1), so
// area(g^{-1}(B(0, r))) = pi r^2 exactly.
#include <diffeocert/verify/coverage.h>

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {

// A model on the corridor, centred on the training goal (0, 6), without search.
CertifyRequest CorridorRequest(const DiffeoMap& net, const geometry::SafeSet& corridor) {
  CertifyRequest q;
  q.map = &net;
  q.safe_set = &corridor;
  q.normalization = Normalization::FromLists({1.0 / 16}, {0.5}, 2);
  q.center_point_world = Eigen::Vector2d(0, 6);
  q.clearance.run_search = false;
  return q;
}

TEST(CoverageTest, ShearMapPreimageOfADiskHasTheDisksArea) {
  ShearMap g;
  const auto box = geometry::SafeSet::ParseWkt("POLYGON((-10 -40, 10 -40, 10 40, -10 40, -10 -40))", "box");
  const CoverageResult r = MeasureCoverage(g, box, Normalization::Identity(2), Eigen::Vector2d(0, 0), 1.0);
  EXPECT_NEAR(r.area, M_PI, 1e-3 * M_PI);
  EXPECT_NEAR(r.value, M_PI / 1600.0, 1e-3 * M_PI / 1600.0);
  EXPECT_TRUE(r.simple);
  EXPECT_LE(r.max_inverse_residual, 1e-14);
  // Off-centre disk of radius 0.5 around z = (0.3, -0.2): area pi/4.
  const CoverageResult r2 = MeasureCoverage(g, box, Normalization::Identity(2), Eigen::Vector2d(0.3, -0.2), 0.5);
  EXPECT_NEAR(r2.area, M_PI / 4, 1e-3 * M_PI / 4);
}

TEST(CoverageTest, BiLipNetCoverageAgreesWithGridCounting) {
  // Independent estimate: the share of a fine grid over the corridor whose
  // image lies in the ball.
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const auto corridor = geometry::SafeSet::Corridor();
  const Normalization n = Normalization::FromLists({1.0 / 16}, {0.5}, 2);
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(Eigen::Vector2d(0, 6))));
  const double r = 0.4;
  const CoverageResult cov = MeasureCoverage(*net, corridor, n, c, r);
  const int G = 800;
  PointBatch x(2, G * G), y;
  for (int i = 0; i < G; ++i)
    for (int j = 0; j < G; ++j)
      x.col(i * G + j) = n.ToModel(Eigen::VectorXd(Eigen::Vector2d(-8 + 16 * (i + 0.5) / G, -8 + 16 * (j + 0.5) / G)));
  net->Evaluate(x, &y);
  int inside = 0;
  for (int k = 0; k < G * G; ++k) inside += (y.col(k) - c).norm() < r;
  const double grid_area = inside * (16.0 / G) * (16.0 / G);
  EXPECT_NEAR(cov.area / grid_area, 1.0, 0.01);
  EXPECT_TRUE(cov.simple);
  // Every vertex of the polygon, most of them inverted from a warm start (the
  // mean of its neighbours' preimages), maps onto the circle.
  ASSERT_GE(cov.points, 1024);  // 64 cold, the rest warm
  PointBatch ring(2, cov.points), image;
  for (int k = 0; k < cov.points; ++k) ring.col(k) = n.ToModel(Eigen::VectorXd(cov.boundary_world[k]));
  net->Evaluate(ring, &image);
  double worst = 0;
  for (int k = 0; k < cov.points; ++k) worst = std::max(worst, std::abs((image.col(k) - c).norm() - r));
  EXPECT_LE(worst, 1e-11);
  // ... in the order of its angles: consecutive vertices are close.
  EXPECT_LE(cov.max_chord, 1e-3 * std::sqrt(corridor.Area()) * (1 + 1e-12));
}

TEST(CoverageTest, ProvedBoundsHoldTheMeasuredPolygonsAsTheyConverge) {
  // The proved coverage (summed over the linear regions) against the polygon
  // through preimages of the circle: as its chords shrink, the polygon's
  // area approaches the bracket, which is ~1e-9 wide.
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const auto corridor = geometry::SafeSet::Corridor();
  CertifyRequest q = CorridorRequest(*net, corridor);
  q.certify_local_constants = true;
  q.local_constants.regions.raster = 0;
  const Certificate c = Certify(q);
  ASSERT_EQ(c.verdict, Verdict::kCertified);
  ASSERT_TRUE(c.coverage && c.coverage->proved);
  const ProvedCoverage& p = *c.coverage->proved;
  const double mid = 0.5 * (p.lower + p.upper);
  EXPECT_LT(p.upper - p.lower, 1e-8 * mid);
  EXPECT_NEAR(p.area_lower / corridor.Area(), p.lower, 1e-12);
  double previous = 1;
  for (double chord : {1e-2, 1e-3, 1e-4}) {
    CoverageOptions o;
    o.max_chord_relative = chord;
    const CoverageResult m = MeasureCoverage(*net, corridor, q.normalization, c.center, c.radius, o);
    const double gap = std::abs(m.value - mid);
    EXPECT_LT(gap, previous) << chord;
    previous = gap;
  }
  EXPECT_LT(previous, 1e-7);  // chords of 1e-4 sqrt(area(X_safe))
}

TEST(DataCheckTest, ReferenceDataAgainstACertifiedSetAndAPlantedUnsafePoint) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const auto corridor = geometry::SafeSet::Corridor();
  LabelledData data = ReadLabelledData(testing::TestVector("reference_corridor_dataset.mat"));
  CertifyRequest q = CorridorRequest(*net, corridor);
  q.measure_coverage = false;
  q.data = &data;
  const Certificate c = Certify(q);
  ASSERT_EQ(c.verdict, Verdict::kCertified);
  ASSERT_TRUE(c.data.has_value());
  EXPECT_EQ(c.data->safe_total, 5000);
  EXPECT_EQ(c.data->unsafe_total, 5000);
  EXPECT_EQ(c.data->unsafe_inside_proved, 0);  // boundary samples: the certificate already excludes them
  // Independent count of safe samples in X'.
  int inside = 0;
  for (int i = 0; i < data.size(); ++i)
    if (data.label(i) == LabelledData::kSafe)
      inside +=
          (net->Evaluate(q.normalization.ToModel(Eigen::VectorXd(data.points.col(i)))) - c.center).norm() < c.radius;
  EXPECT_EQ(c.data->safe_inside, inside);
  // Plant an "unsafe" label on the goal itself: it is inside X', a data violation.
  LabelledData planted = data;
  planted.points.conservativeResize(2, data.size() + 1);
  planted.points.col(data.size()) = Eigen::Vector2d(0, 6);
  planted.label.conservativeResize(data.size() + 1);
  planted.label(data.size()) = LabelledData::kUnsafe;
  planted.cost.conservativeResize(data.size() + 1);
  planted.cost(data.size()) = INFINITY;
  planted.raw_label.conservativeResize(data.size() + 1);
  planted.raw_label(data.size()) = 1;
  q.data = &planted;
  const Certificate v = Certify(q);
  EXPECT_EQ(v.verdict, Verdict::kViolated);
  EXPECT_EQ(v.data->unsafe_inside_proved, 1);
  EXPECT_EQ(v.data->unsafe_inside_indices.at(0), data.size());
}

}  // namespace
}  // namespace diffeocert::verify
