// The paper's Example 1 shear map: X_safe is a polygon through points of
// g^{-1}(circle of radius 1.1), from the exact inverse. Branch-and-bound must
// certify r = 1 and refute r = 1.2.
#include <gtest/gtest.h>

#include <cmath>

#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {}  // namespace

// Shared by the tests below (also outside the first anonymous namespace).
geometry::SafeSet ShearSafeSet(double radius, int vertices) {
  ShearMap g;
  PointBatch z(2, vertices);
  for (int k = 0; k < vertices; ++k) {
    const double th = 2 * M_PI * k / vertices;
    z.col(k) << radius * std::cos(th), radius * std::sin(th);
  }
  const PointBatch x = g.Inverse(z);
  geometry::PolygonWithHoles p;
  for (int k = 0; k < vertices; ++k) p.outer.vertices.push_back(x.col(k));
  return geometry::SafeSet::FromPolygons({p}, "shear-1.1");
}

// min over `samples`+1 evenly spaced points of every edge of |g(x)|: an upper bound on r*.
double SampledMinimum(const ShearMap& g, const geometry::SafeSet& set, int samples) {
  double m = 1e300;
  for (const auto& e : set.BoundaryEdges())
    for (int i = 0; i <= samples; ++i)
      m = std::min(m, g.Evaluate(Eigen::VectorXd(e.a + (static_cast<double>(i) / samples) * (e.b - e.a))).norm());
  return m;
}

namespace {

TEST(ShearCertificateTest, CertifiedAtOneAndViolatedAtOnePointTwo) {
  ShearMap g;
  const auto set = ShearSafeSet(1.1, 256);
  CertifyRequest q;
  q.map = &g;
  q.safe_set = &set;
  q.normalization = Normalization::Identity(2);
  q.center = Eigen::Vector2d(0, 0);
  q.radius = 1.0;
  q.clearance.run_search = false;
  const Certificate c = Certify(q);
  EXPECT_EQ(c.verdict, Verdict::kCertified) << c.explanation;
  EXPECT_EQ(c.clearance.method, ClearanceMethod::kBranchAndBound);
  EXPECT_TRUE(c.clearance.proved);
  ASSERT_TRUE(c.clearance.branch_and_bound.has_value());
  EXPECT_GT(c.clearance.branch_and_bound->boxes, 0);
  // Chords of the curve come a little inside the circle: r* is just below 1.1.
  EXPECT_GT(c.clearance.lower_bound, 1.09);
  EXPECT_LT(c.clearance.upper_bound, 1.1 + 1e-12);
  EXPECT_LE((c.clearance.upper_bound - c.clearance.lower_bound) / c.clearance.upper_bound, 1e-6);
  // The vertices lie on g^{-1}(circle 1.1) exactly (up to rounding): the bound cannot exceed 1.1.
  EXPECT_EQ(c.center_status, Verdict::kCertified);
  // det G = 1: area(X') = pi exactly; the coverage is proved around it, and
  // the measured polygon (chords of 1e-3 sqrt(area)) agrees to 1e-5.
  ASSERT_TRUE(c.coverage && c.coverage->proved);
  const ProvedCoverage& p = *c.coverage->proved;
  EXPECT_LE(p.area_lower, M_PI);
  EXPECT_GE(p.area_upper, M_PI);
  EXPECT_LT(p.area_upper - p.area_lower, 1e-14);
  EXPECT_NEAR(p.lower, M_PI / set.Area(), 1e-12);  // area(X_safe): a proved 256-gon shoelace
  EXPECT_NEAR(c.coverage->polygon_value, p.lower, 1e-5 * p.lower);
  EXPECT_EQ(c.coverage->value, 0.5 * (p.lower + p.upper));  // the proof's, not the polygon's

  q.radius = 1.2;
  const Certificate v = Certify(q);
  EXPECT_EQ(v.verdict, Verdict::kViolated);
  const Eigen::VectorXd gw = g.Evaluate(Eigen::VectorXd(v.clearance.witness.x_model));
  EXPECT_LE(gw.norm(), 1.2);
}

TEST(ShearCertificateTest, BranchAndBoundMatchesDenseSampling) {
  ShearMap g;
  const auto set = ShearSafeSet(1.1, 64);
  ClearanceOptions options;
  options.run_search = false;
  options.branch_and_bound.tolerance = 1e-9;
  const ClearanceResult r = BoundaryClearance(g, set, Normalization::Identity(2), Eigen::Vector2d(0, 0), options);
  const double sampled = SampledMinimum(g, set, 2000);
  EXPECT_TRUE(r.proved);
  EXPECT_LE(r.lower_bound, sampled);
  EXPECT_NEAR(r.upper_bound / sampled, 1.0, 1e-6);
  EXPECT_LE((r.upper_bound - r.lower_bound) / r.upper_bound, 1e-9);
}

TEST(ShearCertificateTest, BudgetStopKeepsASoundLowerBoundAndSaysSo) {
  ShearMap g;
  const auto set = ShearSafeSet(1.1, 64);
  ClearanceOptions options;
  options.run_search = false;
  options.branch_and_bound.tolerance = 1e-12;
  options.branch_and_bound.max_boxes = 200;  // below the 64 x 16 initial boxes: no refinement at all
  const ClearanceResult r = BoundaryClearance(g, set, Normalization::Identity(2), Eigen::Vector2d(0, 0), options);
  EXPECT_TRUE(r.proved);
  EXPECT_FALSE(r.gap_closed);
  EXPECT_EQ(r.branch_and_bound->boxes, 64 * 16);
  EXPECT_LT(r.lower_bound, r.upper_bound);
  EXPECT_LE(r.lower_bound, SampledMinimum(g, set, 500));
}

// The search beside branch-and-bound, as much as it can matter: with the gap
// closed a cross-check (64 batched samples, 17 points on the witness box's
// edge interval), never below the proof; with the budget stopping the
// refinement the full search, whose point (its enclosure, rounded up) becomes
// the upper bound, at the dense sampling's minimum; on request the full search beside a closed gap.
TEST(ShearCertificateTest, SearchRunsAsMuchAsItCanMatter) {
  ShearMap g;
  const auto set = ShearSafeSet(1.1, 64);
  const double sampled = SampledMinimum(g, set, 2000);
  ClearanceOptions options;
  options.branch_and_bound.tolerance = 1e-9;
  const ClearanceResult r = BoundaryClearance(g, set, Normalization::Identity(2), Eigen::Vector2d(0, 0), options);
  ASSERT_TRUE(r.gap_closed && r.search.has_value());
  EXPECT_EQ(r.search->role, SearchRole::kCrossCheck);
  EXPECT_EQ(r.search->samples, 64);
  EXPECT_EQ(r.search->evaluations, 64 + 17);
  EXPECT_GE(r.search->value, r.lower_bound);
  EXPECT_LE(r.search->value, sampled * (1 + 1e-3));

  options.full_search = true;
  const ClearanceResult f = BoundaryClearance(g, set, Normalization::Identity(2), Eigen::Vector2d(0, 0), options);
  EXPECT_EQ(f.search->role, SearchRole::kFull);
  EXPECT_GT(f.search->evaluations, 1000);
  EXPECT_GE(f.search->value, f.lower_bound);
  EXPECT_NEAR(f.search->value / sampled, 1.0, 1e-6);
  EXPECT_EQ(f.lower_bound, r.lower_bound);

  options.full_search = false;
  options.branch_and_bound.tolerance = 1e-12;
  options.branch_and_bound.max_boxes = 200;  // no refinement: the gap stays open
  const ClearanceResult o = BoundaryClearance(g, set, Normalization::Identity(2), Eigen::Vector2d(0, 0), options);
  ASSERT_FALSE(o.gap_closed);
  EXPECT_EQ(o.search->role, SearchRole::kGapSearch);
  EXPECT_GE(o.search->value, o.lower_bound);
  // The search's point, enclosed and rounded up, is the upper bound.
  EXPECT_LE(o.upper_bound, o.search->value * (1 + 1e-12));
  EXPECT_NEAR(o.upper_bound / sampled, 1.0, 1e-6);
}

}  // namespace
}  // namespace diffeocert::verify
