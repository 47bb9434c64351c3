// The finisher (verify/region_finisher.cpp) run on one tile through the
// internal steps, against the unsplit code's numbers for that tile (recorded
// from commit 9e1ffbe's EnumerateRegions with keep_tiles, to the last bit),
// and its proved bounds against dense samples of the forward map.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iostream>

#include "tests/support/test_support.h"
#include "tests/verify/region_fingerprint.h"
#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/linear_regions_internal.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/region_finisher_internal.h>
#include <diffeocert/verify/region_sampling_internal.h>
#include <diffeocert/verify/region_tiling_internal.h>

namespace diffeocert::verify::regions {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

struct OneTile {
  std::unique_ptr<BiLipNet> net;
  Normalization n = CorridorScenario::ModelNormalization();
  RegionTile tile;
  EnumerationContext ctx;
};

// What EnumerateRegions does for tiles_per_axis = 1, raster 50, step by step.
OneTile FinishOneTile(const std::string& model) {
  OneTile t;
  t.net = BiLipNet::Load(testing::TestVector(model + ".safetensors"));
  const ReluBiLipNetEnclosure enclosure(*t.net);
  const ModelDomain d = DomainInModel(geometry::ConvexHull(SafeSet::Corridor()), t.n);
  EnumerationContext& ctx = t.ctx;
  ctx.net = t.net.get();
  ctx.w = &enclosure.weights();
  ctx.center = t.net->Evaluate(t.n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  ctx.radius = 0.5;
  ctx.options.tiles_per_axis = 1;
  ctx.options.raster = 50;
  RegionEnumerationResult::Sampled sampled;
  SampleHints(*t.net, d.cell, t.n, &ctx, &sampled);
  const std::vector<ConvexCell> tiles = CutIntoTiles(d.cell, 1);
  EXPECT_EQ(tiles.size(), 1u);
  ctx.x0 = TileCentre(tiles[0]);
  RegionEnumerationResult::Raster raster;
  raster.lo = d.world_lo;
  raster.hi = d.world_hi;
  raster.nx = raster.ny = 50;
  std::atomic<int64_t> budget{ctx.options.max_regions};
  EXPECT_TRUE(EnumerateLinearRegions(
      ctx, tiles[0], &budget, std::chrono::steady_clock::now() + std::chrono::hours(1),
      [&](const std::vector<Region>& cells) { Finisher(ctx, t.n, raster, &t.tile).FinishAll(cells); }));
  ctx.w = nullptr;  // the enclosure ends here
  return t;
}

void Expect(const std::string& name, const RegionTile& tile, const std::string& expected) {
  const std::string got = testing::TileFingerprint(tile);
  if (std::getenv("DIFFEOCERT_PRINT_FINGERPRINTS")) std::cout << name << "\n" << got;
  EXPECT_EQ(got, expected) << name;
}

TEST(RegionFinisher, SmallModelsTileMatchesTheUnsplitCode) {
  const OneTile t = FinishOneTile("tv_small");
  Expect("tv_small", t.tile,
         "regions 385 x_prime 3 ambiguous 1464 flip_sets 2856 precise 19 fallback 0\n"
         "sigma_min_lower 0x1.7f56c928b572cp+2 sigma_max_upper 0x1.469d76c9751c1p+4 hull 0x1.85199b2a52d7cp+5\n"
         "velocity 0x1.55ec015d7d314p-3 kappa 0x1.b43cda21bf0afp+1 jacobian_error 0x1.c002b33db415ep-38\n"
         "areas 0x1.1bc77b0158397p-7 0x1.fb90e2140036p-1\n"
         "min_sigma_min 3 [0x1.7f56c928b635dp+2 0x1.f665e18ce1e9bp+3 0x1.55ec015d7d13bp-3 0x1.7f56c928b593ep+2 "
         "0x1.469d76c9751c1p+4 3 3 0x1.f648e3259a6c1p-2 0x1.443476dda9f7fp-1] [0x1.9e67cff8b343dp+2 "
         "0x1.818fb50c78a1ap+3 0x1.55ec015d7d2fap-3 0x1.7f56c928b5749p+2 0x1.f665e18ce2795p+3 5 4 0x1.085731c4a97f7p-1 "
         "0x1p+0] [0x1.13ddce203964p+3 0x1.469d76c974c1fp+4 0x1.55ec015d7d314p-3 0x1.7f56c928b572cp+2 "
         "0x1.469d76c9751p+4 5 4 0x1.22830061f3f97p-1 0x1p+0]\n"
         "max_sigma_max 3 [0x1.13ddce203964p+3 0x1.469d76c974c1fp+4 0x1.55ec015d7d314p-3 0x1.7f56c928b572cp+2 "
         "0x1.469d76c9751p+4 5 4 0x1.22830061f3f97p-1 0x1p+0] [0x1.7f56c928b635dp+2 0x1.f665e18ce1e9bp+3 "
         "0x1.55ec015d7d13bp-3 0x1.7f56c928b593ep+2 0x1.469d76c9751c1p+4 3 3 0x1.f648e3259a6c1p-2 "
         "0x1.443476dda9f7fp-1] [0x1.9e67cff8b343dp+2 0x1.818fb50c78a1ap+3 0x1.55ec015d7d2fap-3 0x1.7f56c928b5749p+2 "
         "0x1.f665e18ce2795p+3 5 4 0x1.085731c4a97f7p-1 0x1p+0]\n"
         "max_sigma_max_hull 8 [0x1.dfc2f166217cfp+3 0x1.85199b2a52904p+5 0x1.1133d18ffd323p-4 0x1.dfc2f16620fc4p+3 "
         "0x1.85199b2a52c92p+5 4 4 0x1.d5eec061afbd6p-3 0x1.9d74ccad9dbb5p-4] [0x1.19a579e923d89p+3 "
         "0x1.7d2ba9115fb97p+5 0x1.d160bc9c99502p-4 0x1.19a579e92387cp+3 0x1.7d2ba9115fe87p+5 4 4 0x1.e7331f19929dp-3 "
         "0x1.a60c94ab9ee58p-4] [0x1.b0d23177e3d42p+3 0x1.753aa028622c7p+5 0x1.2ed4f36f3eee2p-4 0x1.b0d23177e35f5p+3 "
         "0x1.753aa0286261ap+5 4 4 0x1.c5546d5f91fb3p-3 0x1.a18f95d8fb6fp-4] [0x1.7700bef860c9fp+2 "
         "0x1.7536416db5b06p+5 0x1.5d85ca3fe3e76p-3 0x1.7700bef860459p+2 0x1.7536416db5dd4p+5 3 3 0x1.e62d7fd4b299ap-3 "
         "0x1.a72b422c5e5bbp-4] [0x1.74bbb8fd7a0e2p+3 0x1.6f779ae39919cp+5 0x1.5fa6a1d698322p-4 0x1.74bbb8fd79a37p+3 "
         "0x1.6f779ae3994e7p+5 3 3 0x1.b8ba9afc3f9bp-3 0x1.b11f5815eb68p-4] [0x1.c83720d3c87d9p+3 0x1.67d47cec30071p+5 "
         "0x1.1f4d8c11b4642p-4 0x1.c83720d3c7ff3p+3 0x1.67d47cec303eap+5 5 4 0x1.d6170ba8f24bap-4 0x0p+0] "
         "[0x1.1d0d436521896p+3 0x1.675920de175d2p+5 0x1.cbd1734149f7dp-4 0x1.1d0d43652126p+3 0x1.675920de17929p+5 3 3 "
         "0x1.ce942129b352ep-3 0x1.c107361d71123p-4] [0x1.d3a578770ae97p+3 0x1.66835c8e7ae9bp+5 0x1.1847b8ac240b5p-4 "
         "0x1.d3a578770a685p+3 0x1.66835c8e7b219p+5 3 3 0x1.5960af12ca62ap-3 0x1.4bbbb83c290d8p-5]\n"
         "max_velocity 3 [0x1.13ddce203964p+3 0x1.469d76c974c1fp+4 0x1.55ec015d7d314p-3 0x1.7f56c928b572cp+2 "
         "0x1.469d76c9751p+4 5 4 0x1.22830061f3f97p-1 0x1p+0] [0x1.9e67cff8b343dp+2 0x1.818fb50c78a1ap+3 "
         "0x1.55ec015d7d2fap-3 0x1.7f56c928b5749p+2 0x1.f665e18ce2795p+3 5 4 0x1.085731c4a97f7p-1 0x1p+0] "
         "[0x1.7f56c928b635dp+2 0x1.f665e18ce1e9bp+3 0x1.55ec015d7d13bp-3 0x1.7f56c928b593ep+2 0x1.469d76c9751c1p+4 3 "
         "3 0x1.f648e3259a6c1p-2 0x1.443476dda9f7fp-1]\n"
         "raster 229 0x1.5b2164df0cd99p+21\n");
}

TEST(RegionFinisher, BoundsHoldOverDenseSamples) {
  const OneTile t = FinishOneTile("tv_uneven");
  ASSERT_TRUE(t.tile.complete);
  const std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(SafeSet::Corridor());
  Eigen::Vector2d lo = hull[0], hi = hull[0];
  for (const auto& v : hull) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const int grid = 150;
  PointBatch x(2, grid * grid), y;
  Eigen::MatrixXd J;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j)
      x.col(i * grid + j) = t.n.ToModel(Eigen::VectorXd(Eigen::Vector2d(
          lo.x() + (hi.x() - lo.x()) * (i + 0.37) / grid, lo.y() + (hi.y() - lo.y()) * (j + 0.61) / grid)));
  t.net->EvaluateWithJacobian(x, &y, &J);
  int in_ball = 0;
  for (int q = 0; q < x.cols(); ++q) {
    const Eigen::Vector2d w = t.n.ToWorld(Eigen::VectorXd(x.col(q)));
    bool in_hull = true;
    for (size_t e = 0; e < hull.size(); ++e) {
      const Eigen::Vector2d a = hull[e], d = hull[(e + 1) % hull.size()] - a;
      in_hull &= d.x() * (w.y() - a.y()) - d.y() * (w.x() - a.x()) >= 0;
    }
    if (!in_hull) continue;
    const Eigen::Vector2d s = Eigen::Map<const Eigen::Matrix2d>(J.col(q).data()).jacobiSvd().singularValues();
    EXPECT_LE(s(0), t.tile.sigma_max_hull_upper);
    if ((y.col(q) - t.ctx.center).norm() >= t.ctx.radius) continue;
    ++in_ball;
    EXPECT_LE(s(0), t.tile.sigma_max_upper);
    EXPECT_GE(s(1), t.tile.sigma_min_lower);
    EXPECT_LE(s(0) / s(1), t.tile.kappa_upper);
  }
  EXPECT_GT(in_ball, 50);
  // The bounds are tight (attained to rounding by the witness candidates).
  ASSERT_FALSE(t.tile.min_sigma_min.empty());
  EXPECT_NEAR(t.tile.min_sigma_min[0].sigma_min / t.tile.sigma_min_lower, 1.0, 1e-9);
  ASSERT_FALSE(t.tile.max_sigma_max.empty());
  EXPECT_NEAR(t.tile.max_sigma_max[0].sigma_max / t.tile.sigma_max_upper, 1.0, 1e-9);
}

}  // namespace
}  // namespace diffeocert::verify::regions
