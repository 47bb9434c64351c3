// Certified local constants (S3-S6) against independent evaluations: dense
// samples of X' through the forward engine's Jacobian, random pairs for the
// velocity, the shear map's closed forms, and planted gates.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Dense>
#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

// sigma_max, sigma_min of a 2 x 2 matrix by Eigen's SVD (not the engine's closed form).
Eigen::Vector2d Sigmas(const Eigen::Matrix2d& G) { return G.jacobiSvd().singularValues(); }

struct Samples {
  double sigma_min = std::numeric_limits<double>::infinity(), sigma_max = 0, sigma_max_hull = 0;
  int in_x_prime = 0;
  std::vector<Eigen::Vector2d> x_prime_model;  // for velocity pairs
};

// A `grid` x `grid` lattice over the world box, through BiLipNet::EvaluateWithJacobian.
Samples Sample(const DiffeoMap& map, const Normalization& n, const std::vector<Eigen::Vector2d>& hull,
               const Eigen::Vector2d& center, double radius, int grid) {
  Eigen::Vector2d lo = hull[0], hi = hull[0];
  for (const auto& v : hull) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  PointBatch x(2, grid * grid), y;
  Eigen::MatrixXd J;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j)
      x.col(i * grid + j) = n.ToModel(Eigen::VectorXd(Eigen::Vector2d(lo.x() + (hi.x() - lo.x()) * (i + 0.37) / grid,
                                                                      lo.y() + (hi.y() - lo.y()) * (j + 0.61) / grid)));
  map.EvaluateWithJacobian(x, &y, &J);
  Samples s;
  for (int q = 0; q < x.cols(); ++q) {
    const Eigen::Vector2d w = n.ToWorld(Eigen::VectorXd(x.col(q)));
    bool in_hull = true;
    for (size_t e = 0; e < hull.size(); ++e)
      in_hull &= geometry::Orientation(hull[e], hull[(e + 1) % hull.size()], w) >= 0;
    if (!in_hull) continue;
    const Eigen::Vector2d sv = Sigmas(Eigen::Map<const Eigen::Matrix2d>(J.col(q).data()));
    s.sigma_max_hull = std::max(s.sigma_max_hull, sv(0));
    if ((y.col(q) - center).norm() >= radius) continue;
    ++s.in_x_prime;
    s.sigma_max = std::max(s.sigma_max, sv(0));
    s.sigma_min = std::min(s.sigma_min, sv(1));
    s.x_prime_model.push_back(x.col(q));
  }
  return s;
}

double RelativeGap(double lo, double hi) { return (hi - lo) / hi; }

// The witness re-evaluates: G at x_model through the forward engine gives `value`.
void ExpectWitness(const DiffeoMap& map, const ConstantWitness& w, int which /*0 max, 1 min*/, double lo, double hi) {
  ASSERT_TRUE(w.found);
  PointBatch y;
  Eigen::MatrixXd J;
  map.EvaluateWithJacobian(PointBatch(w.x_model), &y, &J);
  const double v = Sigmas(Eigen::Map<const Eigen::Matrix2d>(J.col(0).data()))(which);
  EXPECT_NEAR(v / w.value, 1.0, 1e-12);
  EXPECT_GE(v, lo * (1 - 1e-12));
  EXPECT_LE(v, hi * (1 + 1e-12));
}

class CorridorModels : public ::testing::TestWithParam<std::string> {};

TEST_P(CorridorModels, BoundsHoldOverDenseSamplesAndMeetTheirWitnesses) {
  const std::string path = GetParam() == "shipped" ? std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors"
                           : GetParam() == "high_coverage"
                               ? std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors"
                               : testing::TestVector(GetParam() + ".safetensors");
  const auto net = BiLipNet::Load(path);
  const SafeSet corridor = SafeSet::Corridor();
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  const ReluBiLipNetEnclosure enclosure(*net);
  ClearanceOptions co;
  co.run_search = false;
  const ClearanceResult cl = BoundaryClearance(enclosure, corridor, n, c, co);
  ASSERT_TRUE(cl.proved);
  const double r = cl.lower_bound;
  ASSERT_GT(r, 0);
  LocalConstantsOptions options;
  options.lambda = 2.0;
  const LocalConstantsResult lc = CertifyLocalConstants(enclosure, corridor, n, c, r, options);
  ASSERT_TRUE(lc.proved);
  ASSERT_TRUE(lc.enumeration.has_value());
  EXPECT_EQ(lc.enumeration->fallback_regions, 0);
  const Samples s = Sample(*net, n, geometry::ConvexHull(corridor), c, r, 300);
  ASSERT_GT(s.in_x_prime, 1000);
  // The proofs bound every sample; the attained sides are attained.
  EXPECT_LE(lc.sigma_min.lower_bound, s.sigma_min);
  EXPECT_GE(lc.sigma_max.upper_bound, s.sigma_max);
  EXPECT_GE(lc.sigma_max_hull.upper_bound, s.sigma_max_hull);
  EXPECT_GE(lc.sigma_max_hull.upper_bound, lc.sigma_max.upper_bound);
  // The engine's own sampling pre-pass (reported as what sampling says) lies
  // within the proofs too, and saw points of X'.
  const auto& pre = lc.enumeration->sampled;
  EXPECT_GT(pre.points_x_prime, 100);
  EXPECT_GE(pre.points, pre.points_x_prime);
  EXPECT_LE(lc.sigma_min.lower_bound, pre.sigma_min);
  EXPECT_GE(lc.sigma_max.upper_bound, pre.sigma_max);
  EXPECT_GE(lc.sigma_max_hull.upper_bound, pre.sigma_max_hull);
  EXPECT_GE(lc.velocity.upper_bound, options.lambda * pre.velocity);
  // Structural bounds bracket the local ones.
  EXPECT_GE(lc.sigma_min.lower_bound, lc.structural->mu * (1 - 1e-12));
  EXPECT_LE(lc.sigma_max_hull.upper_bound, lc.structural->nu * (1 + 1e-12));
  // Relu maps: the proved bounds and the attained values agree to rounding.
  EXPECT_LE(RelativeGap(lc.sigma_min.lower_bound, lc.sigma_min.upper_bound), 1e-9);
  // (On the shipped model this was 21% loose while near-kink flips were
  // refuted against 16 half-planes around the ball instead of the ball.)
  EXPECT_LE(RelativeGap(lc.sigma_max.lower_bound, lc.sigma_max.upper_bound), 1e-9);
  EXPECT_LE(RelativeGap(lc.sigma_max_hull.lower_bound, lc.sigma_max_hull.upper_bound), 1e-9);
  ExpectWitness(*net, lc.sigma_min.witness, 1, lc.sigma_min.lower_bound, lc.sigma_min.upper_bound);
  ExpectWitness(*net, lc.sigma_max.witness, 0, lc.sigma_max.lower_bound, lc.sigma_max.upper_bound);
  ExpectWitness(*net, lc.sigma_max_hull.witness, 0, lc.sigma_max_hull.lower_bound, lc.sigma_max_hull.upper_bound);
  // The X' witnesses lie in X'.
  for (const auto* w : {&lc.sigma_min.witness, &lc.sigma_max.witness})
    EXPECT_LT((net->Evaluate(Eigen::VectorXd(w->x_model)) - c).norm(), r);
  // Velocity: the bound holds over random pairs of samples and over the attained pair.
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<size_t> pick(0, s.x_prime_model.size() - 1);
  PointBatch xs(2, 4000), gs(2, 4000), ys, zs;
  for (int q = 0; q < 4000; ++q) {
    xs.col(q) = s.x_prime_model[pick(rng)];
    gs.col(q) = s.x_prime_model[pick(rng)];
  }
  Eigen::MatrixXd J;
  net->EvaluateWithJacobian(xs, &ys, &J);
  net->Evaluate(gs, &zs);
  double sampled = 0;
  for (int q = 0; q < 4000; ++q) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(q).data());
    sampled =
        std::max(sampled, (options.lambda * G.partialPivLu().solve(Eigen::Vector2d(zs.col(q) - ys.col(q)))).norm());
  }
  EXPECT_LE(sampled, lc.velocity.upper_bound);
  ASSERT_TRUE(lc.velocity.attained_found);
  EXPECT_GE(lc.velocity.attained, sampled * 0.5);  // Ipopt's pair is a real worst case, not a sample
  EXPECT_LE(lc.velocity.attained, lc.velocity.upper_bound);
  {
    const Eigen::Vector2d x = n.ToModel(Eigen::VectorXd(lc.velocity.x_world));
    const Eigen::Vector2d xg = n.ToModel(Eigen::VectorXd(lc.velocity.goal_world));
    EXPECT_LT((net->Evaluate(Eigen::VectorXd(x)) - c).norm(), r);
    EXPECT_LT((net->Evaluate(Eigen::VectorXd(xg)) - c).norm(), r);
  }
  // World units: the corridor's model = world / 16 + 1/2.
  EXPECT_NEAR(lc.velocity.upper_bound_world / lc.velocity.upper_bound, 16.0, 1e-12 * 16);
  EXPECT_NEAR(lc.velocity.paper_bound, 2 * options.lambda * r / lc.structural->mu, 1e-9 * lc.velocity.paper_bound);
  EXPECT_LE(lc.velocity.upper_bound, lc.velocity.paper_bound);
  // Finite time (S8), stability, barrier.
  EXPECT_NEAR(lc.velocity.finite_time_upper * lc.sigma_min.lower_bound, options.lambda, 1e-12);
  EXPECT_NEAR(lc.velocity.finite_time_lower * lc.sigma_max.upper_bound, options.lambda, 1e-12);
  EXPECT_LE(lc.kappa_lower, lc.kappa_upper);
  EXPECT_NEAR(lc.kappa_upper, lc.sigma_max_hull.upper_bound / lc.sigma_min.lower_bound, 1e-12 * lc.kappa_upper);
  EXPECT_LE(lc.kappa_upper, lc.kappa_structural);
  EXPECT_LE(RelativeGap(lc.kappa_lower, lc.kappa_upper), 2e-9);
  EXPECT_LT(lc.max_pushforward_residual, 1e-6);
  EXPECT_LE(lc.min_barrier_margin, 0.0);
  EXPECT_GT(lc.min_barrier_margin, -1e-5);
  RecordProperty("regions", std::to_string(lc.regions));
}

INSTANTIATE_TEST_SUITE_P(TestModels, CorridorModels,
                         ::testing::Values("tv_small", "tv_lognu", "tv_uneven", "shipped", "high_coverage"));

TEST(LocalConstantsTest, PaperSizeModelOnARoomAroundTheGoal) {
  // tv_paper_size has ~230,000 regions over the whole corridor (a minute; see the
  // benchmark); a room around the training goal keeps the test short and
  // still pushes every cell through the 12 layers of 512 units.
  const auto net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  const SafeSet room = SafeSet::ParseWkt("POLYGON((-1.5 5, 1.5 5, 1.5 7.5, -1.5 7.5, -1.5 5))", "room");
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  const ReluBiLipNetEnclosure enclosure(*net);
  ClearanceOptions co;
  co.run_search = false;
  const ClearanceResult cl = BoundaryClearance(enclosure, room, n, c, co);
  ASSERT_TRUE(cl.proved);
  const double r = cl.lower_bound;
  const LocalConstantsResult lc = CertifyLocalConstants(enclosure, room, n, c, r);
  ASSERT_TRUE(lc.proved);
  const Samples s = Sample(*net, n, geometry::ConvexHull(room), c, r, 200);
  ASSERT_GT(s.in_x_prime, 1000);
  EXPECT_LE(lc.sigma_min.lower_bound, s.sigma_min);
  EXPECT_GE(lc.sigma_max.upper_bound, s.sigma_max);
  EXPECT_GE(lc.sigma_max_hull.upper_bound, s.sigma_max_hull);
  EXPECT_LE(RelativeGap(lc.sigma_min.lower_bound, lc.sigma_min.upper_bound), 1e-9);
  EXPECT_LE(RelativeGap(lc.sigma_max.lower_bound, lc.sigma_max.upper_bound), 1e-9);
  EXPECT_LE(RelativeGap(lc.sigma_max_hull.lower_bound, lc.sigma_max_hull.upper_bound), 1e-9);
  ExpectWitness(*net, lc.sigma_min.witness, 1, lc.sigma_min.lower_bound, lc.sigma_min.upper_bound);
  ExpectWitness(*net, lc.sigma_max.witness, 0, lc.sigma_max.lower_bound, lc.sigma_max.upper_bound);
  EXPECT_LE(lc.velocity.attained, lc.velocity.upper_bound);
  RecordProperty("regions", std::to_string(lc.regions));
}

// The worst velocity pair of a linear region (A = G^{-1} constant) against a
// search that does not assume the extreme-point argument: z over a grid of
// the polygon's box, its edges and the circle (the points of P ∩ B), s over
// 512 angles. Random regions crossing, inside and around the circle, and
// slivers whose piece of the circle is a short arc between the 64 angles a
// grid start would try.
TEST(LocalConstantsTest, WorstPairOfALinearRegionBeatsADenseSearchAndIsAttained) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> unit(0, 1);
  int cases = 0;
  for (int trial = 0; trial < 80; ++trial) {
    Eigen::Matrix2d A;
    A << 6 * unit(rng) - 3, 6 * unit(rng) - 3, 6 * unit(rng) - 3, 6 * unit(rng) - 3;
    if (std::abs(A.determinant()) < 0.05) continue;
    const Eigen::Vector2d c(unit(rng) - 0.5, unit(rng) - 0.5);
    const double r = 0.5 + 1.5 * unit(rng);
    // A convex polygon: 3-7 points at sorted angles on a circle about q (counter-clockwise).
    const bool sliver = trial % 4 == 0;
    const double qa = 2 * M_PI * unit(rng);
    const double rho = sliver ? 0.01 * r : r * (0.1 + 1.5 * unit(rng));
    const Eigen::Vector2d q =
        sliver ? Eigen::Vector2d(c + r * Eigen::Vector2d(std::cos(qa), std::sin(qa)))
               : Eigen::Vector2d(c + r * 1.2 * unit(rng) * Eigen::Vector2d(std::cos(qa), std::sin(qa)));
    std::vector<double> angles(3 + trial % 5);
    for (double& a : angles) a = 2 * M_PI * unit(rng);
    std::sort(angles.begin(), angles.end());
    std::vector<Eigen::Vector2d> P;
    for (double a : angles) P.push_back(q + rho * Eigen::Vector2d(std::cos(a), std::sin(a)));
    auto inside = [&](const Eigen::Vector2d& z, double slack) {
      for (size_t i = 0; i < P.size(); ++i) {
        const Eigen::Vector2d a = P[i], b = P[(i + 1) % P.size()];
        if ((b - a).x() * (z - a).y() - (b - a).y() * (z - a).x() < -slack) return false;
      }
      return (z - c).norm() <= r * (1 + slack);
    };
    auto max_over_s = [&](const Eigen::Vector2d& z) {
      double best = 0;
      for (int k = 0; k < 512; ++k)
        best = std::max(best,
                        (A * (c + r * Eigen::Vector2d(std::cos(k * M_PI / 256), std::sin(k * M_PI / 256)) - z)).norm());
      return best;
    };
    double dense = -1;
    Eigen::Vector2d lo = P[0], hi = P[0];
    for (const auto& v : P) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
    std::vector<Eigen::Vector2d> zs;
    for (int i = 0; i <= 40; ++i)
      for (int j = 0; j <= 40; ++j) zs.push_back(lo + (hi - lo).cwiseProduct(Eigen::Vector2d(i / 40.0, j / 40.0)));
    for (size_t e = 0; e < P.size(); ++e)
      for (int k = 0; k < 200; ++k) zs.push_back(P[e] + (P[(e + 1) % P.size()] - P[e]) * (k / 200.0));
    for (int k = 0; k < 4096; ++k)
      zs.push_back(c + r * Eigen::Vector2d(std::cos(k * M_PI / 2048), std::sin(k * M_PI / 2048)));
    for (const auto& z : zs)
      if (inside(z, 0)) dense = std::max(dense, max_over_s(z));
    if (dense < 0) continue;  // P misses the ball
    ++cases;
    const LinearRegionPair p = WorstPairOfLinearRegion(A, c, r, P);
    EXPECT_GE(p.value, dense * (1 - 1e-12)) << "trial " << trial;
    EXPECT_TRUE(inside(p.z, 1e-12)) << "trial " << trial;
    EXPECT_NEAR((p.s - c).norm(), r, 1e-12 * r) << "trial " << trial;
    EXPECT_NEAR(p.value, (A * (p.s - p.z)).norm(), 1e-14 * p.value) << "trial " << trial;
  }
  EXPECT_GE(cases, 40);
}

TEST(LocalConstantsTest, ShearMapMatchesItsClosedForms) {
  // G = [[1, 0], [phi'(x1), 1]]: sigma_max = (|a| + sqrt(a^2 + 4)) / 2 at a = phi'(x1),
  // sigma_min = 1 / sigma_max; on X' = g^{-1}(B(0, 1)), x1 = z1 ranges over (-1, 1).
  ShearMap g;
  const ShearMapEnclosure enclosure(g);
  const SafeSet box = SafeSet::ParseWkt("POLYGON((-2 -6, 2 -6, 2 6, -2 6, -2 -6))", "box");
  const LocalConstantsResult lc =
      CertifyLocalConstants(enclosure, box, Normalization::Identity(2), Eigen::Vector2d(0, 0), 1.0);
  double amax = 0, ahull = 0;
  for (int i = 0; i <= 2'000'000; ++i) {
    const double x = -1 + 2.0 * i / 2'000'000;
    amax = std::max(amax, std::abs(ShearMap::PhiPrime(x)));
    ahull = std::max(ahull, std::abs(ShearMap::PhiPrime(2 * x)));
  }
  const double M = 0.5 * (amax + std::sqrt(amax * amax + 4)), Mh = 0.5 * (ahull + std::sqrt(ahull * ahull + 4));
  EXPECT_TRUE(lc.proved);
  EXPECT_EQ(lc.method, LocalConstantsMethod::kBranchAndBound);
  EXPECT_LE(lc.sigma_max.lower_bound, M * (1 + 1e-12));
  EXPECT_GE(lc.sigma_max.upper_bound, M);
  EXPECT_LE(RelativeGap(lc.sigma_max.lower_bound, lc.sigma_max.upper_bound), 1e-8);
  EXPECT_NEAR(lc.sigma_min.lower_bound * lc.sigma_max.upper_bound, 1.0, 1e-14);
  EXPECT_GE(lc.sigma_max_hull.upper_bound, Mh);
  EXPECT_LE(RelativeGap(lc.sigma_max_hull.lower_bound, lc.sigma_max_hull.upper_bound), 1e-8);
  // The witness is in X' and re-evaluates.
  const Eigen::VectorXd z = g.Evaluate(Eigen::VectorXd(lc.sigma_max.witness.x_model));
  EXPECT_LT(z.norm(), 1.0);
  const Eigen::Vector2d sv = Sigmas(g.Jacobian(Eigen::VectorXd(lc.sigma_max.witness.x_model)));
  EXPECT_NEAR(sv(0), lc.sigma_max.witness.value, 1e-12 * sv(0));
  // |f| <= 2 lambda r sigma_max and a pair attaining a good share of it.
  EXPECT_NEAR(lc.velocity.upper_bound, 2 * lc.sigma_max.upper_bound, 1e-12 * lc.velocity.upper_bound);
  ASSERT_TRUE(lc.velocity.attained_found);
  EXPECT_LE(lc.velocity.attained, lc.velocity.upper_bound);
  EXPECT_GT(lc.velocity.attained, 0.5 * lc.velocity.upper_bound);
}

TEST(LocalConstantsTest, GatesCertifyViolateOrStayInconclusive) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet corridor = SafeSet::Corridor();
  CertifyRequest q;
  q.map = net.get();
  q.safe_set = &corridor;
  q.normalization = CorridorScenario::ModelNormalization();
  q.center_point_world = CorridorScenario::TrainingGoal();
  q.clearance.run_search = false;
  q.measure_coverage = false;
  const Certificate plain = Certify(q);
  ASSERT_EQ(plain.verdict, Verdict::kCertified);
  ASSERT_TRUE(plain.local_constants.has_value());
  const LocalConstantsResult& lc = *plain.local_constants;
  // Above the proved bound: certified. Below the witness: violated. In between: inconclusive.
  auto gate = [&](LocalConstantGates g) {
    std::vector<GateResult> out;
    EvaluateGates(g, &lc, &out);
    EXPECT_EQ(out.size(), 1u);
    return out.empty() ? Verdict::kInconclusive : out[0].status;
  };
  LocalConstantGates g;
  g.max_kappa = lc.kappa_upper * 1.01;
  EXPECT_EQ(gate(g), Verdict::kCertified);
  g.max_kappa = lc.kappa_lower * 0.99;
  EXPECT_EQ(gate(g), Verdict::kViolated);
  if (lc.kappa_lower < lc.kappa_upper) {
    g.max_kappa = 0.5 * (lc.kappa_lower + lc.kappa_upper);
    EXPECT_EQ(gate(g), Verdict::kInconclusive);
  }
  g = {};
  g.min_sigma = lc.sigma_min.lower_bound * 0.99;
  EXPECT_EQ(gate(g), Verdict::kCertified);
  g.min_sigma = lc.sigma_min.upper_bound * 1.01;
  EXPECT_EQ(gate(g), Verdict::kViolated);
  g = {};
  g.max_velocity_world = lc.velocity.upper_bound_world * 1.01;
  EXPECT_EQ(gate(g), Verdict::kCertified);
  g.max_velocity_world = lc.velocity.attained_world * 0.99;
  EXPECT_EQ(gate(g), Verdict::kViolated);
  // Through Certify: a violated gate makes the verdict violated.
  q.gates = g;
  const Certificate v = Certify(q);
  EXPECT_EQ(v.verdict, Verdict::kViolated);
  ASSERT_EQ(v.gates.size(), 1u);
  EXPECT_EQ(v.gates[0].status, Verdict::kViolated);
  // Without the local constants a gate cannot be decided.
  q.certify_local_constants = false;
  EXPECT_EQ(Certify(q).verdict, Verdict::kInconclusive);
}

// tv_uneven on the corridor, centred at the image of the training goal.
struct UnevenOnTheCorridor {
  std::unique_ptr<BiLipNet> net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  Normalization n = CorridorScenario::ModelNormalization();
  Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  ReluBiLipNetEnclosure enclosure{*net};
  std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(SafeSet::Corridor());
};

// Two enumerations that must agree to the last bit: counts, bounds, witness
// candidates and the raster.
void ExpectSameEnumeration(const RegionEnumerationResult& a, const RegionEnumerationResult& b) {
  EXPECT_EQ(a.regions, b.regions);
  EXPECT_EQ(a.regions_x_prime, b.regions_x_prime);
  EXPECT_EQ(a.flip_sets, b.flip_sets);
  EXPECT_EQ(a.sigma_min_lower, b.sigma_min_lower);
  EXPECT_EQ(a.sigma_max_upper, b.sigma_max_upper);
  EXPECT_EQ(a.sigma_max_hull_upper, b.sigma_max_hull_upper);
  EXPECT_EQ(a.velocity_factor_upper, b.velocity_factor_upper);
  EXPECT_EQ(a.kappa_region_upper, b.kappa_region_upper);
  ASSERT_EQ(a.max_sigma_max.size(), b.max_sigma_max.size());
  for (size_t i = 0; i < a.max_sigma_max.size(); ++i) {
    EXPECT_EQ(a.max_sigma_max[i].sigma_max_upper, b.max_sigma_max[i].sigma_max_upper);
    EXPECT_EQ(a.max_sigma_max[i].polygon, b.max_sigma_max[i].polygon);
  }
  ASSERT_EQ(a.raster.sigma_min.size(), b.raster.sigma_min.size());
  for (size_t i = 0; i < a.raster.sigma_min.size(); ++i)
    if (!(std::isnan(a.raster.sigma_min[i]) && std::isnan(b.raster.sigma_min[i]))) {
      ASSERT_EQ(a.raster.sigma_min[i], b.raster.sigma_min[i]) << "pixel " << i;
    }
}

TEST(RegionEnumerationTest, ResultsDoNotDependOnTheThreadCountAndTilesOnlyToRounding) {
  const UnevenOnTheCorridor setup;
  const auto& [net, n, c, enclosure, hull] = setup;
  RegionEnumerationOptions a, b;
  b.tiles_per_axis = 3;
  const RegionEnumerationResult ra = EnumerateRegions(enclosure, hull, n, c, 0.5, a);
  const RegionEnumerationResult rb = EnumerateRegions(enclosure, hull, n, c, 0.5, b);
  // Different tilings cut cells differently; the proved constants agree to rounding.
  EXPECT_NEAR(ra.sigma_min_lower / rb.sigma_min_lower, 1.0, 1e-9);
  EXPECT_NEAR(ra.sigma_max_upper / rb.sigma_max_upper, 1.0, 1e-9);
  EXPECT_NEAR(ra.sigma_max_hull_upper / rb.sigma_max_hull_upper, 1.0, 1e-9);
  // One thread or two: identical to the last bit (tiles are independent and merge in order).
  RegionEnumerationResult r1, r2;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    r1 = EnumerateRegions(enclosure, hull, n, c, 0.5, a);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    r2 = EnumerateRegions(enclosure, hull, n, c, 0.5, a);
  }
  ExpectSameEnumeration(r1, r2);
}

}  // namespace
}  // namespace diffeocert::verify

namespace diffeocert::verify {
namespace {

// The enumeration split over processes (`certify --shard K/N`): each shard
// enumerates its tiles only (and is incomplete on its own); every shard's
// tiles, passed back, give the single run's result to the last bit, and a
// shard's missing tile leaves the result incomplete, never a bound.
TEST(RegionEnumerationTest, TilesSplitOverShardsCombineToTheSingleRun) {
  const UnevenOnTheCorridor setup;
  const auto& [net, n, c, enclosure, hull] = setup;
  const RegionEnumerationResult single = EnumerateRegions(enclosure, hull, n, c, 0.5, {});
  ASSERT_TRUE(single.complete);
  auto tiles = std::make_shared<std::vector<RegionTile>>();
  int64_t regions = 0;
  for (int k = 1; k <= 3; ++k) {
    RegionEnumerationOptions o;
    o.tile_shard = EdgeShard{k, 3};
    o.keep_tiles = true;
    const RegionEnumerationResult part = EnumerateRegions(enclosure, hull, n, c, 0.5, o);
    EXPECT_FALSE(part.complete);  // the other shards' tiles are not reached
    EXPECT_EQ(part.sigma_max_upper, std::numeric_limits<double>::infinity());
    EXPECT_EQ(part.tiles_total, single.tiles_total);
    for (const RegionTile& t : part.tiles) {
      EXPECT_EQ(t.index % 3, k - 1);
      regions += t.regions;
    }
    tiles->insert(tiles->end(), part.tiles.begin(), part.tiles.end());
  }
  EXPECT_EQ(regions, single.regions);
  EXPECT_EQ(static_cast<int>(tiles->size()), single.tiles_total);
  // In any order.
  std::reverse(tiles->begin(), tiles->end());
  RegionEnumerationOptions merged_options;
  merged_options.precomputed_tiles = tiles;
  const RegionEnumerationResult merged = EnumerateRegions(enclosure, hull, n, c, 0.5, merged_options);
  EXPECT_TRUE(merged.complete);
  ExpectSameEnumeration(merged, single);
  // One tile short: enumerated here (the default shard is every tile), same result.
  const int left_out = tiles->back().index;
  tiles->pop_back();
  const RegionEnumerationResult short_one = EnumerateRegions(enclosure, hull, n, c, 0.5, merged_options);
  EXPECT_TRUE(short_one.complete);
  EXPECT_EQ(short_one.sigma_min_lower, single.sigma_min_lower);
  EXPECT_EQ(short_one.regions, single.regions);
  // ... unless it is not this process's share (tile 0, left out above, is
  // shard 1's of 2): then the result is incomplete and claims nothing.
  ASSERT_EQ(left_out, 0);
  merged_options.tile_shard = EdgeShard{2, 2};
  const RegionEnumerationResult missing = EnumerateRegions(enclosure, hull, n, c, 0.5, merged_options);
  EXPECT_FALSE(missing.complete);
  EXPECT_EQ(missing.sigma_min_lower, 0.0);
  EXPECT_EQ(missing.sigma_max_hull_upper, std::numeric_limits<double>::infinity());
  merged_options.tile_shard = EdgeShard{};
  // A tile given twice is an error of the caller.
  tiles->push_back(tiles->front());
  EXPECT_THROW(EnumerateRegions(enclosure, hull, n, c, 0.5, merged_options), Error);
}

}  // namespace
}  // namespace diffeocert::verify
