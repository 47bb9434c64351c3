// The exact restriction against direct evaluation: every piece must be linear
// and match g at its ends and middle within its own error bound.
#include <diffeocert/verify/relu_sweep.h>

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace diffeocert::verify {
namespace {

TEST(ReluSweepTest, PiecesCoverTheSegmentAndMatchG) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const WeightErrorBounds w = BoundWeightErrors(*net);
  const Eigen::Vector2d a(0.1, 0.2), b(0.9, 0.7);
  SweepStats stats;
  const auto pieces = SweepSegment(*net, w, a, b, 0.0, 1.0, 0.0, {}, &stats);
  ASSERT_GT(pieces.size(), 5u);
  EXPECT_LE(pieces.front().t_mid - pieces.front().h, 0.0);
  EXPECT_GE(pieces.back().t_mid + pieces.back().h, 1.0);
  for (size_t i = 0; i + 1 < pieces.size(); ++i)  // no gaps between consecutive pieces
    EXPECT_GE(pieces[i].t_mid + pieces[i].h, pieces[i + 1].t_mid - pieces[i + 1].h);
  for (const auto& p : pieces) {
    for (double s : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
      const double t = std::clamp(p.t_mid + s * p.h, 0.0, 1.0);
      const Eigen::VectorXd g = net->Evaluate(Eigen::VectorXd(a + t * (b - a)));
      const Eigen::Vector2d form = p.c + (t - p.t_mid) * p.l;
      EXPECT_LE((g - form).norm(), p.error + 1e-13) << "t=" << t;
    }
    EXPECT_LT(p.error, 1e-9);
  }
  EXPECT_EQ(static_cast<int64_t>(pieces.size()) - 1, stats.splits);
}

// Intervals of one segment in one batch (what the exact sweep's jobs do): the
// pieces of each interval one by one, in order, the same parameters exactly
// (splits do not depend on the batch) and the forms within the last bits; and
// each piece still matches g within its own bound.
TEST(ReluSweepTest, IntervalsInOneBatchGiveThePiecesOfEachInterval) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const WeightErrorBounds w = BoundWeightErrors(*net);
  const Eigen::Vector2d a(0.1, 0.2), b(0.9, 0.7);
  const std::vector<std::pair<double, double>> intervals = {{0.0, 0.25}, {0.25, 0.5}, {0.5, 0.8}, {0.8, 1.0}};
  for (const bool precise : {false, true}) {
    SweepOptions o;
    o.jacobian_products = o.accurate_products = precise;
    SweepStats batch_stats, single_stats;
    const auto batch = SweepSegmentIntervals(*net, w, a, b, intervals, 1e-12, o, &batch_stats);
    std::vector<SegmentPiece> single;
    for (const auto& [lo, hi] : intervals) {
      const auto part = SweepSegment(*net, w, a, b, lo, hi, 1e-12, o, &single_stats);
      single.insert(single.end(), part.begin(), part.end());
    }
    ASSERT_EQ(batch.size(), single.size());
    EXPECT_GT(batch.size(), intervals.size() + 3);
    EXPECT_EQ(batch_stats.splits, single_stats.splits);
    EXPECT_EQ(batch_stats.relaxed_units, single_stats.relaxed_units);
    for (size_t i = 0; i < batch.size(); ++i) {
      EXPECT_EQ(batch[i].t_mid, single[i].t_mid) << i;
      EXPECT_EQ(batch[i].h, single[i].h) << i;
      EXPECT_LE((batch[i].c - single[i].c).norm(), 1e-13) << i;
      EXPECT_LE((batch[i].l - single[i].l).norm(), 1e-13) << i;
      EXPECT_NEAR(batch[i].error, single[i].error, 1e-6 * single[i].error) << i << (precise ? " precise" : " plain");
      for (double s : {-1.0, 0.0, 1.0}) {
        const double t = std::clamp(batch[i].t_mid + s * batch[i].h, 0.0, 1.0);
        const Eigen::VectorXd g = net->Evaluate(Eigen::VectorXd(a + t * (b - a)));
        EXPECT_LE((g - (batch[i].c + (t - batch[i].t_mid) * batch[i].l)).norm(), batch[i].error + 1e-13) << t;
      }
    }
  }
}

TEST(ReluSweepTest, AffineSegmentDistanceMatchesClosedForms) {
  const Eigen::Vector2d z0(0, 0);
  // Segment from (-1, 2) to (1, 2): distance 2 at s = 0.
  auto d = AffineSegmentDistance(Eigen::Vector2d(0, 2), Eigen::Vector2d(1, 0), 1.0, z0);
  EXPECT_NEAR(d.lower, 2.0, 1e-14);
  EXPECT_NEAR(d.upper, 2.0, 1e-14);
  EXPECT_LE(d.lower, 2.0);
  EXPECT_GE(d.upper, 2.0);
  // Segment from (3, 4) to (5, 4): nearest point (3, 4) at distance 5.
  d = AffineSegmentDistance(Eigen::Vector2d(4, 4), Eigen::Vector2d(1, 0), 1.0, z0);
  EXPECT_LE(d.lower, 5.0);
  EXPECT_NEAR(d.lower, 5.0, 1e-14);
  EXPECT_NEAR(d.argmin, -1.0, 0);
}

TEST(ReluSweepTest, SoundEvaluateBoundsTheDoubleEvaluation) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  const WeightErrorBounds w = BoundWeightErrors(*net);
  const Eigen::Vector2d x(0.3, 0.6);
  const SoundValue v = SoundEvaluate(*net, w, x);
  const Eigen::VectorXd g = net->Evaluate(Eigen::VectorXd(x));
  EXPECT_LE((g - v.value).norm(), v.error);
  EXPECT_GT(v.error, 0.0);
  EXPECT_LT(v.error, 1e-6);
  // The test vectors (an independent float64 implementation) lie within the bound.
  const auto tv = testing::ReadJson(testing::TestVector("tv_paper_size.json"));
  for (size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d xi(tv["points"][i][0].get<double>(), tv["points"][i][1].get<double>());
    const Eigen::Vector2d gi(tv["g"][i][0].get<double>(), tv["g"][i][1].get<double>());
    const SoundValue vi = SoundEvaluate(*net, w, xi);
    EXPECT_LE((gi - vi.value).norm(), vi.error) << i;
  }
}

}  // namespace
}  // namespace diffeocert::verify

namespace diffeocert::verify {
namespace {

TEST(ReluSweepTest, JacobianProductBoundsAreTighterAndStillHold) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  const WeightErrorBounds w = BoundWeightErrors(*net);
  const Eigen::Vector2d a(0.05, 0.95), b(0.4, 0.95);  // part of the corridor's top wall
  SweepOptions precise;
  precise.jacobian_products = true;
  SweepStats stats;
  const auto plain = SweepSegment(*net, w, a, b, 0.0, 1.0, 0.0);
  const auto tight = SweepSegment(*net, w, a, b, 0.0, 1.0, 0.0, precise, &stats);
  // With error-free split products as well: tighter still, and still true.
  SweepOptions accurate = precise;
  accurate.accurate_products = true;
  const auto tightest = SweepSegment(*net, w, a, b, 0.0, 1.0, 0.0, accurate);
  ASSERT_EQ(tightest.size(), tight.size());
  for (size_t i = 0; i < tightest.size(); ++i) {
    EXPECT_LT(tightest[i].error, tight[i].error);
    EXPECT_LT((tightest[i].c - tight[i].c).norm(), 1e-12);
    for (double sgn : {-1.0, 0.0, 1.0}) {
      const double t = std::clamp(tightest[i].t_mid + sgn * tightest[i].h, 0.0, 1.0);
      const Eigen::VectorXd g = net->Evaluate(Eigen::VectorXd(a + t * (b - a)));
      EXPECT_LE((g - (tightest[i].c + (t - tightest[i].t_mid) * tightest[i].l)).norm(), tightest[i].error + 1e-13);
    }
  }
  ASSERT_EQ(plain.size(), tight.size());
  EXPECT_GT(stats.stable_layers, stats.unstable_layers);
  int tighter = 0;
  for (size_t i = 0; i < tight.size(); ++i) {
    EXPECT_LE(tight[i].error, plain[i].error);
    tighter += tight[i].error < 0.5 * plain[i].error;
    for (double s : {-1.0, 0.0, 1.0}) {
      const double t = std::clamp(tight[i].t_mid + s * tight[i].h, 0.0, 1.0);
      const Eigen::VectorXd g = net->Evaluate(Eigen::VectorXd(a + t * (b - a)));
      EXPECT_LE((g - (tight[i].c + (t - tight[i].t_mid) * tight[i].l)).norm(), tight[i].error + 1e-13);
    }
  }
  // At least twice as tight on a good share of the pieces of this deep model
  // (measured: 67 of 179; pieces whose tube meets kinks in many layers gain less).
  EXPECT_GT(tighter, static_cast<int>(tight.size()) / 4) << tighter << " of " << tight.size();
}

}  // namespace
}  // namespace diffeocert::verify
