// The exact sweep's cutoff (SweepCutoff): a piece the sweep stops following
// must carry a true lower bound of |g - c| (checked against dense sampling of
// its interval, also with a deliberately poor anchor), the pieces it does
// follow must be the ones a sweep without the cutoff gives, bit for bit, and
// the clearance's bounds must not move.
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/clearance_engines.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/relu_sweep.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;

struct Deep {
  std::unique_ptr<BiLipNet> net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  WeightErrorBounds w = BoundWeightErrors(*net);
  Normalization n = CorridorScenario::ModelNormalization();
  Eigen::Vector2d goal = n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal()));
  Eigen::Vector2d center = net->Evaluate(Eigen::VectorXd(goal));
};
const Deep& D() {
  static const Deep d;
  return d;
}

// min over t in [lo, hi] of |g(a + t (b - a)) - c| at `count` + 1 points.
double SampledMin(const BiLipNet& net, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double lo, double hi,
                  const Eigen::Vector2d& c, int count) {
  PointBatch x(2, count + 1), y;
  for (int i = 0; i <= count; ++i) x.col(i) = a + (lo + (hi - lo) * i / count) * (b - a);
  net.Evaluate(x, &y);
  return (y.colwise() - c).colwise().norm().minCoeff();
}

TEST(SweepCutoffTest, TheAnchorsEnclosuresHoldAndMuRestIsTheProductOfTheLayersMu) {
  const Deep& d = D();
  const SweepCutoff cut = MakeSweepCutoff(*d.net, d.w, d.goal, d.center, 1.0);
  ASSERT_EQ(cut.anchor.size(), d.net->mon_layers().size());
  // The anchor's double forward pass (the engine's own layers) at each monotone layer's input.
  Eigen::MatrixXd y = d.goal, out;
  double product = 1;
  for (const auto& L : d.net->mon_layers()) product *= L.mu;
  for (int k = 0; k < d.net->depth(); ++k) {
    BiLipNet::ApplyUni(d.net->uni_layers()[k], y, 1, &out);
    y = out;
    EXPECT_LE((Eigen::Vector2d(y.col(0)) - cut.anchor[k]).norm(), cut.anchor_error[k] + 1e-15) << k;
    EXPECT_GT(cut.anchor_error[k], 0) << k;
    EXPECT_LT(cut.anchor_error[k], 1e-8) << k;
    // mu_rest_k: the exact layers' product from k on, a little below the double one.
    EXPECT_LE(cut.mu_rest[k], product) << k;
    EXPECT_GT(cut.mu_rest[k], product * (1 - 1e-10)) << k;
    product /= d.net->mon_layers()[k].mu;
    BiLipNet::ApplyMon(d.net->mon_layers()[k], y, 1, &out);
    y = out;
  }
  // The anchor is the centre's preimage: delta is rounding only.
  EXPECT_GT(cut.delta, 0);
  EXPECT_LT(cut.delta, 1e-8);
}

// Along the corridor's walls, with the threshold at the sampled minimum, a
// mid-range one, and a poor anchor (0.05 off the preimage: delta ~ |g(x_a) - c|).
TEST(SweepCutoffTest, CutPiecesHaveTrueLowerBoundsAndTheOthersAreTheSweepsPieces) {
  const Deep& d = D();
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  std::vector<ModelSegment> edges;
  for (const auto& e : corridor.BoundaryEdges()) edges.push_back(ToModelSegment(e, d.n));
  double sampled = 1e300;
  for (const auto& e : edges) sampled = std::min(sampled, SampledMin(*d.net, e.a, e.b, 0, 1, d.center, 400));
  struct Setting {
    Eigen::Vector2d anchor;
    double threshold;
  };
  int cut_total = 0;
  for (const Setting& s : {Setting{d.goal, sampled}, Setting{d.goal, 2 * sampled},
                           Setting{d.goal + Eigen::Vector2d(0.05, 0.0), sampled}}) {
    const SweepCutoff cut = MakeSweepCutoff(*d.net, d.w, s.anchor, d.center, s.threshold);
    SweepOptions with;
    with.cutoff = &cut;
    int cut_here = 0;
    for (size_t e = 0; e < edges.size(); e += 3) {  // every third wall: a few seconds
      const auto& edge = edges[e];
      SweepStats all_stats, cut_stats;
      const auto all = SweepSegment(*d.net, d.w, edge.a, edge.b, 0, 1, edge.input_error, {}, &all_stats);
      const auto some = SweepSegment(*d.net, d.w, edge.a, edge.b, 0, 1, edge.input_error, with, &cut_stats);
      std::vector<SegmentPiece> cut_pieces;
      size_t next = 0;  // pieces followed to the end appear, in order, among the sweep's
      double covered = 0;
      for (const SegmentPiece& p : some) {
        EXPECT_LE(p.t_mid - p.h, covered + 1e-12) << "a gap before t = " << p.t_mid;
        covered = std::max(covered, p.t_mid + p.h);
        if (p.cut()) {
          ++cut_here;
          EXPECT_GT(p.cut_lower, s.threshold);
          cut_pieces.push_back(p);
          continue;
        }
        while (next < all.size() && all[next].t_mid != p.t_mid) ++next;
        ASSERT_LT(next, all.size()) << "a followed piece the plain sweep does not have, t = " << p.t_mid;
        EXPECT_EQ(all[next].h, p.h);
        EXPECT_EQ(all[next].c, p.c);
        EXPECT_EQ(all[next].l, p.l);
        EXPECT_EQ(all[next].error, p.error);
      }
      EXPECT_GE(covered, 1.0);
      // Each cut piece's bound against 33 points of its interval, all in one batch.
      constexpr int kPoints = 32;
      PointBatch x(2, static_cast<Eigen::Index>(cut_pieces.size()) * (kPoints + 1)), y;
      for (size_t i = 0; i < cut_pieces.size(); ++i) {
        const double lo = std::max(0.0, cut_pieces[i].t_mid - cut_pieces[i].h);
        const double hi = std::min(1.0, cut_pieces[i].t_mid + cut_pieces[i].h);
        for (int j = 0; j <= kPoints; ++j)
          x.col(static_cast<Eigen::Index>(i) * (kPoints + 1) + j) =
              edge.a + (lo + (hi - lo) * j / kPoints) * (edge.b - edge.a);
      }
      d.net->Evaluate(x, &y);
      for (size_t i = 0; i < cut_pieces.size(); ++i) {
        const double sampled_min =
            (y.middleCols(static_cast<Eigen::Index>(i) * (kPoints + 1), kPoints + 1).colwise() - d.center)
                .colwise()
                .norm()
                .minCoeff();
        EXPECT_LE(cut_pieces[i].cut_lower, sampled_min) << "edge " << e << ", piece at t = " << cut_pieces[i].t_mid;
      }
      EXPECT_EQ(cut_stats.cut_pieces, std::count_if(some.begin(), some.end(), [](const auto& p) { return p.cut(); }));
      EXPECT_LE(cut_stats.splits, all_stats.splits);
    }
    cut_total += cut_here;
    if (s.threshold == sampled && s.anchor == d.goal) {
      EXPECT_GT(cut_here, 20);
    }
  }
  EXPECT_GT(cut_total, 40);
}

// The whole clearance with and without the cutoff, and with the anchor from
// the inverse instead of the centre point: the same bounds and witness.
TEST(SweepCutoffTest, ClearanceIsTheSameWithAndWithoutTheCutoff) {
  const Deep& d = D();
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const ReluBiLipNetEnclosure enc(*d.net, &d.w);
  ClearanceOptions off;
  off.run_search = false;
  off.exact.cutoff = false;
  ClearanceOptions on = off;
  on.exact.cutoff = true;
  ClearanceOptions on_inverse = on;
  on.exact.anchor_model = d.goal;
  const ClearanceResult a = BoundaryClearance(enc, corridor, d.n, d.center, off);
  for (const ClearanceOptions& o : {on, on_inverse}) {
    const ClearanceResult b = BoundaryClearance(enc, corridor, d.n, d.center, o);
    EXPECT_EQ(a.lower_bound, b.lower_bound);
    EXPECT_EQ(a.upper_bound, b.upper_bound);
    EXPECT_EQ(a.max_piece_error, b.max_piece_error);
    EXPECT_EQ(a.witness.edge, b.witness.edge);
    EXPECT_EQ(a.witness.t, b.witness.t);
    ASSERT_TRUE(a.exact_sweep && b.exact_sweep);
    EXPECT_EQ(a.exact_sweep->cut_pieces, 0);
    EXPECT_GT(b.exact_sweep->cut_pieces, 1000);  // measured: 2,049 of 2,317
    EXPECT_LT(b.exact_sweep->pieces, a.exact_sweep->pieces / 4);
    EXPECT_EQ(a.exact_sweep->refined_pieces, b.exact_sweep->refined_pieces);
  }
}

}  // namespace
}  // namespace diffeocert::verify
