// The gate split by boundary edge: merging the shards of any split gives
// exactly the single run's clearance (bounds, witness, counts, cross-check),
// including splits with more shards than edges and a cap on pass 2 that only
// the whole boundary may exceed.
#include <gtest/gtest.h>

#include "tests/support/test_support.h"
#include "tools/scale_inputs.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/certificate_parts.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

void ExpectSameClearance(const ClearanceResult& a, const ClearanceResult& b) {
  EXPECT_EQ(a.lower_bound, b.lower_bound);
  EXPECT_EQ(a.upper_bound, b.upper_bound);
  EXPECT_EQ(a.max_piece_error, b.max_piece_error);
  EXPECT_EQ(a.witness.edge, b.witness.edge);
  EXPECT_EQ(a.witness.t, b.witness.t);
  EXPECT_EQ(a.witness.value, b.witness.value);
  EXPECT_EQ(a.witness.x_world, b.witness.x_world);
  EXPECT_EQ(a.worst_case_by, b.worst_case_by);
  EXPECT_EQ(a.worst_case_confirmed, b.worst_case_confirmed);
  EXPECT_EQ(a.edges, b.edges);
  EXPECT_EQ(a.evaluations, b.evaluations);
  ASSERT_TRUE(a.exact_sweep && b.exact_sweep);
  EXPECT_EQ(a.exact_sweep->pieces, b.exact_sweep->pieces);
  EXPECT_EQ(a.exact_sweep->splits, b.exact_sweep->splits);
  EXPECT_EQ(a.exact_sweep->relaxed_units, b.exact_sweep->relaxed_units);
  EXPECT_EQ(a.exact_sweep->cut_pieces, b.exact_sweep->cut_pieces);
  EXPECT_EQ(a.exact_sweep->refined_pieces, b.exact_sweep->refined_pieces);
  EXPECT_EQ(a.exact_sweep->stable_layers, b.exact_sweep->stable_layers);
  EXPECT_EQ(a.exact_sweep->unstable_layers, b.exact_sweep->unstable_layers);
  ASSERT_EQ(a.search.has_value(), b.search.has_value());
  if (a.search) {
    EXPECT_EQ(a.search->value, b.search->value);
    EXPECT_EQ(a.search->edge, b.search->edge);
    EXPECT_EQ(a.search->t, b.search->t);
    EXPECT_EQ(a.search->found_by, b.search->found_by);
    EXPECT_EQ(a.search->evaluations, b.search->evaluations);
    EXPECT_EQ(a.search->samples, b.search->samples);
    EXPECT_EQ(a.search->role, b.search->role);
  }
}

ClearanceResult Split(const MapEnclosure& enc, const SafeSet& set, const Normalization& n, const Eigen::Vector2d& c,
                      const ClearanceOptions& o, int shards) {
  std::vector<ClearancePart> parts;
  for (int k = 1; k <= shards; ++k) parts.push_back(BoundaryClearancePart(enc, set, n, c, o, EdgeShard{k, shards}));
  return MergeClearanceParts(parts);
}

struct Case {
  std::string model;
  int vertices;  // 0: the corridor itself, else the noisy corridor
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.model << (c.vertices ? " noisy " + std::to_string(c.vertices) : "");
}

class ShardMergeTest : public ::testing::TestWithParam<Case> {};

TEST_P(ShardMergeTest, AnySplitMergesToTheSingleRun) {
  const Case p = GetParam();
  const auto net =
      BiLipNet::Load(p.model == "corridor" ? std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors"
                                           : testing::TestVector(p.model + ".safetensors"));
  const SafeSet set =
      p.vertices ? SafeSet::FromPolygons(tools::NoisyCorridor(p.vertices, 2e-3, 7), "noisy") : SafeSet::Corridor();
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  const ReluBiLipNetEnclosure enc(*net);
  for (bool search : {true, false}) {
    for (int cap : {1024, 2}) {
      ClearanceOptions o;
      o.run_search = search;
      o.exact.max_refined_pieces = cap;
      const ClearanceResult whole = BoundaryClearance(enc, set, n, c, o);
      ASSERT_TRUE(whole.proved);
      EXPECT_EQ(whole.search.has_value(), search);
      for (int shards : {1, 2, 3, 7, 17}) {
        SCOPED_TRACE("search " + std::to_string(search) + ", cap " + std::to_string(cap) + ", " +
                     std::to_string(shards) + " shards");
        ExpectSameClearance(Split(enc, set, n, c, o, shards), whole);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Models, ShardMergeTest,
                         ::testing::Values(Case{"tv_small", 0}, Case{"tv_uneven", 0}, Case{"corridor", 0},
                                           Case{"corridor", 600}, Case{"tv_paper_size", 0}),
                         [](const auto& info) { return info.param.model + (info.param.vertices ? "_noisy" : ""); });

TEST(ShardMergeTest, CrossCheckAgreesWithTheProof) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet set = SafeSet::Corridor();
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  const ClearanceResult r = BoundaryClearance(*net, set, n, c, {});
  ASSERT_TRUE(r.search.has_value());
  EXPECT_EQ(r.search->role, SearchRole::kCrossCheck);
  // max(64, edges / 4) samples on the boundary, 17 points on the witness piece.
  EXPECT_EQ(r.search->samples, 64);
  EXPECT_EQ(r.search->evaluations, 64 + 17);
  // Double values of boundary points never undercut the proof...
  EXPECT_GE(r.search->value, r.lower_bound);
  // ...and the witness piece's points include the witness itself.
  EXPECT_LE(r.search->value, r.witness.value);
  // With Ipopt from the witness (on request) it lands there too (it stops at
  // its first acceptable iterate: g has kinks at the piece's ends).
  ClearanceOptions with_ipopt;
  with_ipopt.search.cross_check_ipopt = true;
  const ClearanceResult i = BoundaryClearance(*net, set, n, c, with_ipopt);
  EXPECT_NEAR(i.search->value, r.witness.value, 1e-7 * r.witness.value);
  EXPECT_GT(i.search->evaluations, r.search->evaluations);
  // The full search, on request: NLopt and Ipopt beside the proof.
  ClearanceOptions full;
  full.full_search = true;
  const ClearanceResult f = BoundaryClearance(*net, set, n, c, full);
  EXPECT_EQ(f.search->role, SearchRole::kFull);
  EXPECT_GT(f.search->evaluations, 1000);
  EXPECT_GE(f.search->value, r.lower_bound);
  EXPECT_EQ(f.lower_bound, r.lower_bound);
  EXPECT_EQ(r.worst_case_by, WorstCaseSource::kExactSweep);
}

TEST(ShardMergeTest, CertificateOfMergedPartsEqualsTheSingleRun) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const SafeSet set = SafeSet::Corridor();
  CertifyRequest q;
  q.map = net.get();
  q.safe_set = &set;
  q.normalization = CorridorScenario::ModelNormalization();
  q.center_point_world = CorridorScenario::TrainingGoal();
  const Certificate whole = Certify(q);
  std::vector<CertificatePart> parts;
  for (int k = 1; k <= 4; ++k) parts.push_back(CertifyPart(q, EdgeShard{k, 4}));
  const auto enclosure = MapEnclosure::For(*net);
  const Certificate merged = MergeCertificateParts(q, parts, enclosure.get());
  EXPECT_EQ(merged.verdict, whole.verdict);
  EXPECT_EQ(merged.radius, whole.radius);
  EXPECT_EQ(merged.explanation, whole.explanation);
  ExpectSameClearance(merged.clearance, whole.clearance);
  ASSERT_EQ(merged.coverage.has_value(), whole.coverage.has_value());
  if (merged.coverage) {
    EXPECT_EQ(merged.coverage->value, whole.coverage->value);
  }
}

TEST(ShardMergeTest, ShardingNeedsTheExactMethod) {
  const SafeSet set = SafeSet::Corridor();
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  CertifyRequest q;
  q.map = net.get();
  q.safe_set = &set;
  q.normalization = CorridorScenario::ModelNormalization();
  q.center_point_world = CorridorScenario::TrainingGoal();
  q.clearance.method = ClearanceMethod::kBranchAndBound;
  EXPECT_THROW(CertifyPart(q, EdgeShard{1, 2}), diffeocert::Error);
  const auto shear = LoadMap("shear");
  q.map = shear.get();
  q.clearance.method = ClearanceMethod::kAuto;
  q.normalization = Normalization::Identity(2);
  q.center_point_world = Eigen::Vector2d(0.1, 0.1);
  EXPECT_THROW(CertifyPart(q, EdgeShard{1, 2}), diffeocert::Error);
}

}  // namespace
}  // namespace diffeocert::verify
