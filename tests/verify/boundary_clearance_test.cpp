// The safety gate on the corridor against independent computations: dense
// sampling (an upper bound on r*), a fine local minimisation (the value), and
// planted violations.
#include <diffeocert/verify/boundary_clearance.h>

#include <gtest/gtest.h>

#include "tests/support/test_models.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/certificate.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

Normalization CorridorNormalization() { return CorridorScenario::ModelNormalization(); }

struct Reference {
  double sampled_min;  // min over dense samples: an upper bound on r*
  double refined_min;  // golden-section refinement around the best samples
};

// Independent of the sweep: plain double evaluations only.
Reference IndependentMinimum(const DiffeoMap& g, const SafeSet& set, const Normalization& n, const Eigen::Vector2d& c) {
  const auto edges = set.BoundaryEdges();
  const int S = 4000;
  Reference r{1e300, 1e300};
  for (const auto& e : edges) {
    PointBatch x(2, S + 1), y;
    for (int i = 0; i <= S; ++i) x.col(i) = n.ToModel(Eigen::VectorXd(e.a + (double(i) / S) * (e.b - e.a)));
    g.Evaluate(x, &y);
    int best = 0;
    for (int i = 0; i <= S; ++i)
      if ((y.col(i) - c).norm() < (y.col(best) - c).norm()) best = i;
    r.sampled_min = std::min(r.sampled_min, (y.col(best) - c).norm());
    // Golden section on [best-1, best+1] / S: g is piecewise linear, |g - c| is
    // convex on each piece and the bracket is tiny.
    auto f = [&](double t) {
      return (g.Evaluate(Eigen::VectorXd(n.ToModel(Eigen::VectorXd(e.a + t * (e.b - e.a))))) - c).norm();
    };
    double lo = std::max(0.0, (best - 1.0) / S), hi = std::min(1.0, (best + 1.0) / S);
    const double phi = (std::sqrt(5.0) - 1) / 2;
    for (int it = 0; it < 100; ++it) {
      const double a = hi - phi * (hi - lo), b = lo + phi * (hi - lo);
      if (f(a) < f(b))
        hi = b;
      else
        lo = a;
    }
    r.refined_min = std::min({r.refined_min, f(0.5 * (lo + hi)), f(0.0), f(1.0)});
  }
  return r;
}

class CorridorTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CorridorTest, BoundsBracketTheIndependentMinimumAndAgreeToRounding) {
  const auto net = BiLipNet::Load(testing::TestVector(GetParam() + ".safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  const Normalization n = CorridorNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  ClearanceOptions options;
  options.run_search = false;
  const ClearanceResult r = BoundaryClearance(*net, corridor, n, c, options);
  const Reference ref = IndependentMinimum(*net, corridor, n, c);
  EXPECT_TRUE(r.proved);
  EXPECT_EQ(r.method, ClearanceMethod::kExact);
  EXPECT_EQ(r.edges, 16);
  EXPECT_LE(r.lower_bound, ref.sampled_min);
  EXPECT_LE(r.lower_bound, ref.refined_min);
  EXPECT_GE(r.upper_bound, r.lower_bound);
  EXPECT_LE(ref.refined_min, r.upper_bound);
  EXPECT_NEAR(ref.refined_min / r.witness.value, 1.0, 1e-9);
  // The gap is the proved rounding of the piece that decides the bounds:
  // upper - lower <= 2 e plus the closed-form distance's own rounding margin
  // (~1e-14 relative), whatever the CPU computes e to be (e is a posteriori
  // in part: -march=native gave 8.8e-10 on the paper-size model, the portable
  // build 4.4e-9, so a fixed 1e-9 held on one machine only). Both deciding
  // pieces are re-bounded in pass 2, whose largest error is max_piece_error.
  // The ceiling is a loose regression guard.
  const double gap = (r.upper_bound - r.lower_bound) / r.upper_bound;
  EXPECT_LE(r.upper_bound - r.lower_bound, 2 * r.max_piece_error + 1e-13 * r.upper_bound)
      << "gap " << gap << ", max piece error " << r.max_piece_error;
  EXPECT_LE(gap, 1e-8) << "gap " << gap;
  // The witness is on the boundary and re-evaluates to (at most) the upper bound.
  EXPECT_NEAR(corridor.DistanceToBoundary(r.witness.x_world), 0.0, 1e-12);
  EXPECT_LE(r.witness.value, r.upper_bound);
  EXPECT_NEAR((net->Evaluate(Eigen::VectorXd(r.witness.x_model)) - c).norm(), r.witness.value, 1e-15);
  RecordProperty("lower_bound", std::to_string(r.lower_bound));
  RecordProperty("pieces", std::to_string(r.exact_sweep->pieces));
}

INSTANTIATE_TEST_SUITE_P(TestModels, CorridorTest, ::testing::ValuesIn(testing::TestVectorNames()));

CertifyRequest CorridorRequest(const DiffeoMap& map, const SafeSet& set) {
  CertifyRequest q;
  q.map = &map;
  q.safe_set = &set;
  q.normalization = CorridorNormalization();
  q.center_point_world = CorridorScenario::TrainingGoal();
  q.clearance.run_search = false;
  return q;
}

TEST(CertifyTest, PlantedViolationJustAboveRStarAndCertificateJustBelow) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = CorridorRequest(*net, corridor);
  const Certificate max = Certify(q);
  ASSERT_EQ(max.verdict, Verdict::kCertified);
  const double r_star = max.clearance.upper_bound;

  q.radius = r_star * (1 + 1e-6);
  const Certificate above = Certify(q);
  EXPECT_EQ(above.verdict, Verdict::kViolated);
  const Eigen::VectorXd gw = net->Evaluate(Eigen::VectorXd(above.clearance.witness.x_model));
  EXPECT_LE((gw - above.center).norm(), *q.radius) << "witness must re-evaluate inside the ball";
  EXPECT_LE(corridor.DistanceToBoundary(above.clearance.witness.x_world), 1e-12);

  q.radius = max.clearance.lower_bound * (1 - 1e-6);
  EXPECT_EQ(Certify(q).verdict, Verdict::kCertified);

  // Between the bounds (inside the rounding gap) the gate must not guess.
  q.radius = 0.5 * (max.clearance.lower_bound + max.clearance.upper_bound);
  if (q.radius > max.clearance.lower_bound && q.radius < max.clearance.upper_bound) {
    EXPECT_EQ(Certify(q).verdict, Verdict::kInconclusive);
  }
}

TEST(CertifyTest, CentreWhosePreimageIsOutsideTheSafeSetIsViolated) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = CorridorRequest(*net, corridor);
  q.center_point_world = Eigen::Vector2d(0.0, 2.0);  // inside the central obstacle
  q.radius = 1e-3;
  const Certificate c = Certify(q);
  EXPECT_EQ(c.center_status, Verdict::kViolated);
  EXPECT_EQ(c.verdict, Verdict::kViolated);
  // Also given as a z-space centre: the preimage comes from the inverse.
  CertifyRequest qz = q;
  qz.center_point_world.reset();
  qz.center = c.center;
  const Certificate cz = Certify(qz);
  EXPECT_EQ(cz.center_status, Verdict::kViolated);
  EXPECT_NEAR(cz.center_check.preimage_world.x(), 0.0, 1e-9);
  EXPECT_NEAR(cz.center_check.preimage_world.y(), 2.0, 1e-9);
}

TEST(CertifyTest, CentreInAHoleIsViolated) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet square =
      SafeSet::ParseWkt("POLYGON((-8 -8, 8 -8, 8 8, -8 8, -8 -8), (-2 -2, -2 2, 2 2, 2 -2, -2 -2))", "square.wkt");
  CertifyRequest q = CorridorRequest(*net, square);
  q.center_point_world = Eigen::Vector2d(0.5, 0.5);
  const Certificate c = Certify(q);
  EXPECT_EQ(c.center_status, Verdict::kViolated);
  EXPECT_EQ(c.verdict, Verdict::kViolated);
  q.center_point_world = Eigen::Vector2d(5.0, 5.0);
  EXPECT_EQ(Certify(q).center_status, Verdict::kCertified);
}

TEST(CertifyTest, SearchAloneNeverCertifies) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q = CorridorRequest(*net, corridor);
  q.clearance.method = ClearanceMethod::kSearch;
  q.radius = 1e-6;
  const Certificate c = Certify(q);
  EXPECT_NE(c.verdict, Verdict::kCertified);
  EXPECT_FALSE(c.clearance.proved);
  // ...but it finds the same worst case as the proof, from above.
  CertifyRequest exact = CorridorRequest(*net, corridor);
  const Certificate e = Certify(exact);
  EXPECT_GE(c.clearance.upper_bound, e.clearance.lower_bound);
  EXPECT_NEAR(c.clearance.upper_bound / e.clearance.upper_bound, 1.0, 1e-6);
  EXPECT_NE(c.clearance.search->found_by, WorstCaseSource::kExactSweep);
}

}  // namespace
}  // namespace diffeocert::verify
