// The dynamic statements: membership in X' with the rounding bounded, the
// gradient flow against the natural gradient flow on the paper's Example 1
// (S9), the moving-goal bound (S7), and every planned corridor pair with start
// and goal in X' staying inside the safe set and reaching its goal (Thm 1).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/certified_set.h>
#include <diffeocert/verify/gradient_flow.h>
#include <diffeocert/verify/moving_goal.h>

namespace diffeocert::verify {
namespace {

const Normalization kIdentity = Normalization::Identity(2);

Eigen::Vector2d ShearX(const Eigen::Vector2d& z) { return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x())); }

std::string ShippedModel() { return std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors"; }

TEST(CertifiedSetTest, InsideOutsideAndOnTheBoundaryOfTheShearBall) {
  const ShearMap g;
  const Eigen::Vector2d c(0, 0);
  EXPECT_EQ(CheckInCertifiedSet(g, kIdentity, c, 1.0, ShearX({0.5, 0.1})).status, Membership::Status::kInside);
  EXPECT_EQ(CheckInCertifiedSet(g, kIdentity, c, 1.0, ShearX({1.5, 0.1})).status, Membership::Status::kOutside);
  // A preimage of the unit circle: |g(x)| = 1 up to the rounding of g, so undecided.
  const Membership m = CheckInCertifiedSet(g, kIdentity, c, 1.0, ShearX({0.6, 0.8}));
  EXPECT_EQ(m.status, Membership::Status::kUndecided);
  EXPECT_LE(m.lower, 1.0);
  EXPECT_GE(m.upper, 1.0);
  EXPECT_LT(m.upper - m.lower, 1e-12);
}

TEST(CertifiedSetTest, NormalisationRoundingIsPartOfTheBound) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const Normalization n = Normalization::FromLists({1.0 / 16}, {0.5}, 2);
  const Eigen::Vector2d x(1.3, -2.1);
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(x)));
  const Membership m = CheckInCertifiedSet(*net, n, c, 1e-3, x);
  EXPECT_EQ(m.status, Membership::Status::kInside);
  EXPECT_EQ(m.distance, 0.0);
  EXPECT_GT(m.upper, 0.0);  // the rounding of g and of the normalisation
  EXPECT_LT(m.upper, 1e-11);
}

// The outward component of the gradient flow at a boundary point of the shear
// ball, from the closed-form Jacobian G = [[1, 0], [phi'(x1), 1]].
double ShearGradientOutward(const Eigen::Vector2d& x, const Eigen::Vector2d& goal, double lambda) {
  const Eigen::Vector2d gx(x.x(), ShearMap::Phi(x.x()) + x.y()), gs(goal.x(), ShearMap::Phi(goal.x()) + goal.y());
  Eigen::Matrix2d G;
  G << 1, 0, ShearMap::PhiPrime(x.x()), 1;
  const Eigen::Vector2d xdot = -lambda * G.transpose() * (gx - gs);
  const Eigen::Vector2d normal = (G.transpose() * gx).normalized();
  return normal.dot(xdot);
}

TEST(GradientFlowTest, ShearExampleHasAWitnessAndTheNaturalFlowNone) {
  // The paper's Example 1: X' = g^{-1}(B(0, 1)); Fig. 5(b) shows the gradient
  // flow pointing outward on part of the boundary for some goal.
  const ShearMap g;
  GradientFlowOptions o;
  const GradientFlowResult r = CompareGradientFlows(g, kIdentity, Eigen::Vector2d::Zero(), 1.0, o);
  ASSERT_TRUE(r.gradient_witness.has_value()) << "max outward " << r.gradient_max_outward;
  const FlowWitness& w = *r.gradient_witness;
  // Re-evaluate independently: the boundary point is on |g(x)| = 1, the goal in X'.
  const Eigen::Vector2d gb(w.boundary_model.x(), ShearMap::Phi(w.boundary_model.x()) + w.boundary_model.y());
  EXPECT_NEAR(gb.norm(), 1.0, 1e-14);
  const Eigen::Vector2d gg(w.goal_model.x(), ShearMap::Phi(w.goal_model.x()) + w.goal_model.y());
  EXPECT_NEAR(gg.norm(), o.goal_radius_fraction, 1e-14);
  EXPECT_TRUE(w.goal_in_x_prime);
  const double outward = ShearGradientOutward(w.boundary_model, w.goal_model, o.lambda);
  EXPECT_GT(outward, 0.1);  // clearly outward, far above rounding
  EXPECT_NEAR(outward, w.outward, 1e-12 * std::abs(outward));
  EXPECT_NEAR(r.gradient_max_outward, w.outward, 1e-9 * std::abs(w.outward));
  std::printf(
      "shear gradient-flow witness: boundary (%.6f, %.6f), goal (%.6f, %.6f), outward %.6f (found by %s, %.3f s)\n",
      w.boundary_world.x(), w.boundary_world.y(), w.goal_world.x(), w.goal_world.y(), w.outward, r.found_by.c_str(),
      r.seconds);
  // The natural gradient flow at the same pair points inward...
  EXPECT_LT(NaturalGradientOutward(g, kIdentity, Eigen::Vector2d::Zero(), w.boundary_model, w.goal_model, 1.0), 0);
  EXPECT_LT(r.natural_max_outward_sampled, 0);
  // ... and at every pair of a dense sample of boundary points and goals in X'.
  double worst_natural = -INFINITY, best_gradient = -INFINITY;
  for (int i = 0; i < 120; ++i) {
    const double a = 2 * M_PI * (i + 0.5) / 120;
    const Eigen::Vector2d xb = ShearX({std::cos(a), std::sin(a)});
    for (int j = 0; j < 60; ++j) {
      const double rho = 0.999 * std::sqrt((j % 10 + 0.5) / 10), b = 2 * M_PI * (j / 10 + 0.25) / 6;
      const Eigen::Vector2d xg = ShearX(rho * Eigen::Vector2d(std::cos(b), std::sin(b)));
      worst_natural =
          std::max(worst_natural, NaturalGradientOutward(g, kIdentity, Eigen::Vector2d::Zero(), xb, xg, 1.0));
      best_gradient = std::max(best_gradient, ShearGradientOutward(xb, xg, 1.0));
    }
  }
  EXPECT_LT(worst_natural, 0);
  // The search's sup over goals (at radius 0.99) is no smaller than any sampled pair at rho <= 0.99.
  EXPECT_GE(r.gradient_max_outward, best_gradient * (1 - 1e-9));
}

// S9's search on the test models must find no less than before: the numbers
// the binary before the search reused the warm Newton's Jacobians (4231124)
// wrote for `certify --scenario corridor --no-coverage --no-local-bounds`
// (sampling only, as certify runs it) and with --full-search (DIRECT-L and
// Ipopt), at the certificates' centres and radii; and any witness is
// re-evaluated from scratch here.
struct RecordedSearch {
  const char* model;  // test vector, or "corridor" (the shipped model)
  double cx, cy, radius;
  bool full;
  double gradient_max_outward, natural_max_outward_sampled;
};

TEST(GradientFlowTest, TheSearchFindsNoLessThanTheRecordedOneOnTheTestModels) {
  const RecordedSearch recorded[] = {
      {"tv_small", -5.512386338672075, -4.360723465206494, 0.999601722261013, false, 0.2782062548150442,
       -0.007834850441618179},
      {"tv_small", -5.512386338672075, -4.360723465206494, 0.999601722261013, true, 0.27820966847030904,
       -0.007834850441618179},
      {"tv_lognu", -1.6082742053659953, -0.8959259526270369, 0.14365863653570005, false, 0.0007491393101580349,
       -0.013157790984087878},
      {"tv_lognu", -1.6082742053659953, -0.8959259526270369, 0.14365863653570005, true, 0.0007587032425560165,
       -0.013157790984087878},
      {"tv_uneven", -0.8384107997939263, -0.8308498393783634, 0.5175166364371492, false, 0.011236389828628051,
       -0.013892284772197765},
      {"tv_uneven", -0.8384107997939263, -0.8308498393783634, 0.5175166364371492, true, 0.011236440054590324,
       -0.013892284772197765},
      {"tv_paper_size", 5.388304620448027, 1.3027140680602118, 0.510138244679274, false, -2.4870902942149165e-05,
       -0.019342974529900813},
      {"corridor", -1.579488765362418, 1.335470650398328, 2.417118823135086, false, 3.1549225589574257,
       -0.0031497376358171625},
      {"corridor", -1.579488765362418, 1.335470650398328, 2.417118823135086, true, 3.1863695625809623,
       -0.0031497376358171625},
  };
  const Normalization n = Normalization::FromLists({0.0625}, {0.5}, 2);
  for (const RecordedSearch& rec : recorded) {
    const std::string path = std::string(rec.model) == "corridor"
                                 ? ShippedModel()
                                 : testing::TestVector(std::string(rec.model) + ".safetensors");
    const auto net = BiLipNet::Load(path);
    const Eigen::Vector2d c(rec.cx, rec.cy);
    GradientFlowOptions o;
    if (!rec.full) o.global_evaluations = o.starts = 0;
    const GradientFlowResult r = CompareGradientFlows(*net, n, c, rec.radius, o);
    const std::string what = std::string(rec.model) + (rec.full ? " full search" : " sampling");
    const double old = rec.gradient_max_outward;
    EXPECT_GE(r.gradient_max_outward, old - 1e-9 * std::abs(old)) << what;
    EXPECT_NEAR(r.natural_max_outward_sampled, rec.natural_max_outward_sampled,
                1e-9 * std::abs(rec.natural_max_outward_sampled))
        << what;
    EXPECT_LT(r.natural_max_outward_sampled, 0) << what;
    ASSERT_EQ(r.gradient_witness.has_value(), old > 0) << what;
    if (!r.gradient_witness) continue;
    // From scratch: the boundary point on |g(x) - c| = r, the goal in X', and
    // the outward component -lambda n . D G^T (g(x) - g(x*)) at the pair
    // (G at a maximiser found by Ipopt may sit on a kink: no finite differences).
    const FlowWitness& w = *r.gradient_witness;
    EXPECT_TRUE(w.goal_in_x_prime) << what;
    const Eigen::Vector2d gb = net->Evaluate(Eigen::VectorXd(w.boundary_model));
    const Eigen::Vector2d gg = net->Evaluate(Eigen::VectorXd(w.goal_model));
    EXPECT_NEAR((gb - c).norm(), rec.radius, 1e-9 * rec.radius) << what;
    EXPECT_LT((gg - c).norm(), rec.radius) << what;
    const Eigen::Matrix2d G = net->Jacobian(Eigen::VectorXd(w.boundary_model));
    const Eigen::Vector2d D = n.scale;
    const Eigen::Vector2d xdot = -o.lambda * (D.asDiagonal() * (G.transpose() * (gb - gg)));
    const Eigen::Vector2d normal = (D.asDiagonal() * (G.transpose() * (gb - c))).normalized();
    EXPECT_NEAR(normal.dot(xdot), w.outward, 1e-12 * std::abs(w.outward)) << what;
    EXPECT_NEAR(w.outward, r.gradient_max_outward, 1e-9 * std::abs(w.outward)) << what;
    EXPECT_GT(w.outward, 0) << what;
  }
}

TEST(GradientFlowTest, WithTheGoalAtTheCentreBothFlowsPointInward) {
  // Fig. 5(a): for x* = g^{-1}(c), V is a barrier for both flows.
  const ShearMap g;
  for (int i = 0; i < 360; ++i) {
    const double a = 2 * M_PI * i / 360;
    const Eigen::Vector2d xb = ShearX({std::cos(a), std::sin(a)});
    EXPECT_LT(GradientFlowOutward(g, kIdentity, Eigen::Vector2d::Zero(), xb, Eigen::Vector2d::Zero(), 1.0), 0);
    EXPECT_LT(NaturalGradientOutward(g, kIdentity, Eigen::Vector2d::Zero(), xb, Eigen::Vector2d::Zero(), 1.0), 0);
  }
}

TEST(MovingGoalTest, TheBoundHoldsOnTheTestPath) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const Eigen::Vector2d c = net->Evaluate(Eigen::VectorXd(Eigen::Vector2d(0.5, 0.5)));
  MovingGoalOptions o;
  o.goal_speed_bound = 0.05;
  o.lambda = 1.5;
  const double kappa = StructuralKappa(*net, kIdentity);
  ASSERT_GT(kappa, 1.0);
  const MovingGoalResult r = CheckMovingGoal(*net, kIdentity, c, 0.2, kappa, "structural", true, o);
  EXPECT_TRUE(r.sampled.holds()) << r.sampled.max_ratio;
  EXPECT_LE(r.sampled.max_ratio, 1.0);
  // The z-space form has no constants and is nearly tight for a goal that keeps moving.
  EXPECT_LE(r.sampled.z_max_ratio, 1.0 + 1e-6);
  EXPECT_GT(r.sampled.z_max_ratio, 0.5);
  EXPECT_GT(r.sampled.max_error, 0.0);
  std::printf("moving goal (tv_small, kappa %.3g): max error %.4g, max error/bound %.3g, z-space ratio %.4f (%s)\n",
              kappa, r.sampled.max_error, r.sampled.max_ratio, r.sampled.z_max_ratio, r.test_path.c_str());
  // A planted kappa too small for this map is caught.
  const MovingGoalResult planted = CheckMovingGoal(*net, kIdentity, c, 0.2, 1e-3, "planted", false, o);
  EXPECT_FALSE(planted.sampled.holds());
}

TEST(MovingGoalTest, ShearGoalPathWithTheSampledKappa) {
  // The shear map has no global bi-Lipschitz constants; on X' = g^{-1}(B(0, 1))
  // the local ratio sigma_max / sigma_min of G bounds the distortion along
  // the paths used (sampled here on a fine grid of the ball's preimage).
  const ShearMap g;
  double smax = 0, smin = INFINITY;
  for (int i = 0; i <= 400; ++i) {
    const double x1 = -1 + 2.0 * i / 400;
    Eigen::Matrix2d G;
    G << 1, 0, ShearMap::PhiPrime(x1), 1;
    const Eigen::Vector2d s = G.jacobiSvd().singularValues();
    smax = std::max(smax, s(0));
    smin = std::min(smin, s(1));
  }
  MovingGoalOptions o;
  o.goal_speed_bound = 0.3;
  const MovingGoalResult r =
      CheckMovingGoal(g, kIdentity, Eigen::Vector2d::Zero(), 1.0, smax / smin, "sampled", false, o);
  EXPECT_TRUE(r.sampled.holds()) << r.sampled.max_ratio;
  EXPECT_LE(r.sampled.z_max_ratio, 1.0 + 1e-6);
}

// Thm 1 on the shipped corridor model: certify, take starts and goals proved
// in X', plan every pair; every sample is inside the corridor and every pair
// reaches its goal. Numbers come from the model at hand.
TEST(CorridorPlanTest, EveryPairWithStartAndGoalInXPrimeStaysInsideAndArrives) {
  const auto net = BiLipNet::Load(ShippedModel());
  const geometry::SafeSet set = geometry::SafeSet::Corridor();
  CertifyRequest q;
  q.map = net.get();
  q.safe_set = &set;
  q.normalization = geometry::CorridorScenario::ModelNormalization();
  q.center_point_world = geometry::CorridorScenario::TrainingGoal();
  q.clearance.run_search = false;
  q.measure_coverage = false;
  q.certify_local_constants = false;
  const Certificate cert = Certify(q);
  ASSERT_EQ(cert.verdict, Verdict::kCertified) << cert.explanation;
  // Candidate points on a grid; keep those proved in X'.
  const auto enclosure = MapEnclosure::For(*net);
  std::vector<Eigen::Vector2d> inside;
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j) {
      const Eigen::Vector2d p(-7.5 + 15.0 * i / 14, -7.5 + 15.0 * j / 14);
      if (CheckInCertifiedSet(*enclosure, q.normalization, cert.center, cert.radius, p).inside()) inside.push_back(p);
    }
  ASSERT_GE(inside.size(), 40u);
  const int S = 10;
  Eigen::Matrix2Xd starts(2, S), goals(2, S);
  for (int i = 0; i < S; ++i) {
    starts.col(i) = inside[(i * 7) % inside.size()];
    goals.col(i) = inside[(i * 13 + 5) % inside.size()];
  }
  PlanOptions o;
  o.t_final = 20;
  o.samples = 201;
  PlanStats stats;
  const std::vector<Trajectory> plans = PlanPairs(*net, q.normalization, starts, goals, o, &stats);
  ASSERT_EQ(plans.size(), static_cast<size_t>(S * S));
  const auto graph = std::make_shared<const geometry::VisibilityGraph>(set);
  double worst_final = 0, worst_ratio = 0;
  for (const Trajectory& tr : plans) {
    for (Eigen::Index k = 0; k < tr.x_world.cols(); ++k)
      ASSERT_EQ(set.Locate(tr.x_world.col(k)), geometry::Location::kInside)
          << tr.start_world.transpose() << " -> " << tr.goal_world.transpose() << " at t = " << tr.t(k);
    // In X' too: |g(x(t)) - c| < r at every sample (in double).
    for (Eigen::Index k = 0; k < tr.z.cols(); ++k) ASSERT_LT((tr.z.col(k) - cert.center).norm(), cert.radius);
    EXPECT_TRUE(tr.arrival_time.has_value()) << tr.start_world.transpose() << " -> " << tr.goal_world.transpose();
    EXPECT_LE(tr.final_error, o.arrival_tolerance);
    EXPECT_LE(tr.max_inverse_residual, 1e-11);
    worst_final = std::max(worst_final, tr.final_error);
    const double geo = geometry::GeodesicDistance(graph, tr.goal_world)(tr.start_world);
    if (geo > 1e-9) worst_ratio = std::max(worst_ratio, tr.path_length / geo);
    // A path inside the set is no shorter than the geodesic to where it ends;
    // on a relu map the refined polyline is the path itself.
    if (geo > 1e-9) {
      EXPECT_GE(tr.path_length, geo - tr.final_error - 1e-9 * geo)
          << tr.start_world.transpose() << " -> " << tr.goal_world.transpose();
    }
  }
  std::printf(
      "corridor: %d pairs, worst final error %.3g, worst path/geodesic %.3f, %lld cold fallbacks of %lld inverses\n",
      S * S, worst_final, worst_ratio, static_cast<long long>(stats.cold_fallbacks),
      static_cast<long long>(stats.inverses));
}

// Path length and largest speed cover the whole path, not only the samples:
// on the shipped (relu) model the refined polyline of 201 samples is the path
// itself, so it is no shorter than the polyline through 20,001 samples (a
// lower bound on the length: its vertices are points of the path) and within
// its chord error above it; its largest speed is no smaller than that of the
// dense samples. These two pairs are where a chord-length criterion alone fell
// 5% short in length and 45% in speed.
TEST(CorridorPlanTest, PathLengthAndSpeedCoverTheWholePath) {
  const auto net = BiLipNet::Load(ShippedModel());
  const Normalization n = geometry::CorridorScenario::ModelNormalization();
  PlanOptions o;
  PlanOptions dense = o;
  dense.samples = 20001;
  for (const auto& [a, b] : {std::pair{Eigen::Vector2d(0, 7.5), Eigen::Vector2d(3.75, -3.75)},
                             std::pair{Eigen::Vector2d(3.75, -7.5), Eigen::Vector2d(7.5, 3.75)}}) {
    const Trajectory tr = PlanTrajectory(*net, n, a, b, o);
    const Trajectory ref = PlanTrajectory(*net, n, a, b, dense);
    // The dense samples alone (no corners, no refinement).
    double ref_length = 0, ref_speed = 0;
    for (Eigen::Index k = 0; k < ref.x_world.cols(); ++k) {
      if (k > 0) ref_length += (ref.x_world.col(k) - ref.x_world.col(k - 1)).norm();
      ref_speed = std::max(ref_speed, ref.velocity_world.col(k).norm());
    }
    std::printf("(%g, %g) -> (%g, %g): length %.9g (dense %.9g), largest speed %.9g (dense %.9g), %lld path points\n",
                a.x(), a.y(), b.x(), b.y(), tr.path_length, ref_length, tr.max_speed, ref_speed,
                static_cast<long long>(tr.path_points));
    EXPECT_GE(tr.path_length, ref_length * (1 - 1e-12));
    EXPECT_LE(tr.path_length, ref_length * (1 + 1e-3));
    EXPECT_GE(tr.max_speed, ref_speed * (1 - 1e-9));
  }
}

}  // namespace
}  // namespace diffeocert::verify
