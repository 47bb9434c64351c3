// The whole enumeration against the numbers of the unsplit code (issue 25:
// verify/region_enumeration.cpp was one 1,476-line file at commit 9e1ffbe,
// where these were recorded with DIFFEOCERT_PRINT_FINGERPRINTS=1): counts, proved bounds, witness candidates and the
// raster of three test vector models on the corridor, to the last bit (hex floats).
#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "tests/support/test_support.h"
#include "tests/verify/region_fingerprint.h"
#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {
namespace {

using geometry::CorridorScenario;
using geometry::SafeSet;

RegionEnumerationResult OnTheCorridor(const std::string& model, int tiles) {
  const auto net = BiLipNet::Load(testing::TestVector(model + ".safetensors"));
  const Normalization n = CorridorScenario::ModelNormalization();
  const Eigen::Vector2d c = net->Evaluate(n.ToModel(Eigen::VectorXd(CorridorScenario::TrainingGoal())));
  const ReluBiLipNetEnclosure enclosure(*net);
  RegionEnumerationOptions o;
  o.tiles_per_axis = tiles;
  o.raster = 50;
  o.keep_tiles = true;
  return EnumerateRegions(enclosure, geometry::ConvexHull(SafeSet::Corridor()), n, c, 0.5, o);
}

void Expect(const std::string& name, const RegionEnumerationResult& r, const std::string& expected) {
  const std::string got = testing::ResultFingerprint(r);
  if (std::getenv("DIFFEOCERT_PRINT_FINGERPRINTS")) {
    std::cout << name << "\n" << got;
    for (const RegionTile& t : r.tiles) std::cout << "tile " << t.index << "\n" << testing::TileFingerprint(t);
  }
  EXPECT_EQ(got, expected) << name;
}

TEST(RegionEnumerationGolden, SmallModelOneTile) {
  Expect("tv_small 1", OnTheCorridor("tv_small", 1),
         "complete 1 regions 385 x_prime 3 ambiguous 1464 flip_sets 2856 precise 19 fallback 0 tiles 1\n"
         "sigma_min_lower 0x1.7f56c928b572cp+2 sigma_max_upper 0x1.469d76c9751c1p+4 hull 0x1.85199b2a52d7cp+5\n"
         "velocity 0x1.55ec015d7d314p-3 kappa 0x1.b43cda21bf0afp+1 jacobian_error 0x1.c002b33db415ep-38\n"
         "areas 0x1.1bc77b0158398p-7 0x1.fb90e21400362p-1\n"
         "sampled 4096 37 0x1.7f56c928b635ap+2 0x1.469d76c974c1ep+4 0x1.85199b2a52904p+5 0x1.2838ea4104888p-3 "
         "0x1.2838ea4104888p+1\n"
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
         "raster 229 0x1.5b2164df0cd97p+21\n");
}
TEST(RegionEnumerationGolden, UnevenModelEightTiles) {
  Expect(
      "tv_uneven 8", OnTheCorridor("tv_uneven", 8),
      "complete 1 regions 6285 x_prime 195 ambiguous 22350 flip_sets 42166 precise 57 fallback 0 tiles 64\n"
      "sigma_min_lower 0x1.c21d5e7fb7d9ap+1 sigma_max_upper 0x1.93570b2790903p+2 hull 0x1.0ca9fab6a56a1p+3\n"
      "velocity 0x1.215d9cf9e3135p-2 kappa 0x1.bb3606bf8ecb3p+0 jacobian_error 0x1.650ed08895e9p-37\n"
      "areas 0x1.21067f5d940cbp-5 0x1.edef980a4352bp-1\n"
      "sampled 4096 144 0x1.c4f693a3da4bap+1 0x1.8defb43359d96p+2 0x1.0ad75a52efe97p+3 0x1.1bdccf767c39p-2 "
      "0x1.1bdccf767c39p+2\n"
      "min_sigma_min 8 [0x1.c21d5e7fbb105p+1 0x1.5a377ef08479dp+2 0x1.1f7257c274006p-2 0x1.c21d5e7fb7f7ap+1 "
      "0x1.5a3be141c8e9p+2 3 3 0x1.94a528c381799p-2 0x1.c5fe78c67a7dfp-1] [0x1.c476d1d744711p+1 0x1.5ea336e0a82f6p+2 "
      "0x1.13fb6c62144e6p-2 0x1.c476d1d741752p+1 0x1.734da60f01651p+2 3 3 0x1.06bd0699b6dc3p-1 0x1.f615311f6883p-1] "
      "[0x1.c4f693a3da4b7p+1 0x1.4460a180e96efp+2 0x1.215d9cf9e3061p-2 0x1.c4f693a3d73dap+1 0x1.6bae2a413c283p+2 3 2 "
      "0x1.d83e47c3422dbp-2 0x1p+0] [0x1.c58dd2f71ff44p+1 0x1.50f5099cb1219p+2 0x1.03f82d3cb3d7cp-2 "
      "0x1.c58dd2f71cd7cp+1 0x1.519e705265abcp+2 3 3 0x1.adbd370cbe7c2p-2 0x1.dc6c11771000ap-1] [0x1.c7883bd358e0bp+1 "
      "0x1.4f253ec945ef5p+2 0x1.20fd1e32bdb7ap-2 0x1.c58dd2f71a00ap+1 0x1.5a3be141c909bp+2 6 6 0x1.946f1d7e450bcp-2 "
      "0x1.ddc63dc75987cp-1] [0x1.c86821d21271cp+1 0x1.4fff0a3a313e4p+2 0x1.20fd1e32bda86p-2 0x1.c58dd2f71a188p+1 "
      "0x1.5681fc6523574p+2 6 5 0x1.b184ba668c97ap-2 0x1p+0] [0x1.c8884078d8ffdp+1 0x1.57de1b20be716p+2 "
      "0x1.1faef65fdf392p-2 0x1.c4f693a3d43f5p+1 0x1.6bae2a413b974p+2 5 4 0x1.f090b12c15762p-2 0x1p+0] "
      "[0x1.ca5643b3ebbe5p+1 0x1.4e2a1fe03d9c6p+2 0x1.20fd1e32bdc88p-2 0x1.c58dd2f719e62p+1 0x1.5581d1a33b3a4p+2 4 4 "
      "0x1.9772f883075e6p-2 0x1.eaed465f7bbe6p-1]\n"
      "max_sigma_max 8 [0x1.faa4a51a7bebep+1 0x1.93570b278e4bcp+2 0x1.129e079abf092p-2 0x1.dd4a274af0f49p+1 "
      "0x1.93570b2790725p+2 5 4 0x1.1dbcba503f18p-1 0x1p+0] [0x1.0aaca5ff74dbcp+2 0x1.8defb43359d94p+2 "
      "0x1.0ed2a410bb951p-2 0x1.e3fa194963e03p+1 0x1.8defb4335bfe9p+2 6 6 0x1.2a2b253fd520ap-1 0x1.a6dc15fc4e1dp-1] "
      "[0x1.ec562f586c8cdp+1 0x1.8de2c64756f8cp+2 0x1.0abe63e14f35dp-2 0x1.e3fa194964fddp+1 0x1.8defb4335c0dap+2 3 3 "
      "0x1.2934426235ee4p-1 0x1.b42f204d5a322p-1] [0x1.09866ced247c5p+2 0x1.8db6d35eecb69p+2 0x1.3957da34f3513p-3 "
      "0x1.fece06ed2b961p+1 0x1.8db6d35eeedacp+2 3 3 0x1.ebb2396e3a51bp-2 0x1.c284e6565cf5dp-1] [0x1.0d3590a00ccb6p+2 "
      "0x1.8be929a0603b2p+2 0x1.02cbb329a82cap-2 0x1.e2199bea56c3bp+1 0x1.8be929a06262dp+2 3 3 0x1.17c68eb599372p-1 "
      "0x1.e2b9dd36528a2p-1] [0x1.05c404c3726e9p+2 0x1.8b10224a9ae2bp+2 0x1.f00d40d52efacp-3 0x1.e253830662e41p+1 "
      "0x1.8defb4335c086p+2 3 3 0x1.27973aa9e355fp-1 0x1.ad5b2b57eceadp-1] [0x1.e3fa19496b6ddp+1 0x1.8a707467f8f41p+2 "
      "0x1.ea2f435eea90dp-3 0x1.e253830663b2p+1 0x1.8defb4335c177p+2 5 5 0x1.26016f817f8fap-1 0x1.b67aa74b6197fp-1] "
      "[0x1.08aafe06e70afp+2 0x1.8a68804fc9ac2p+2 0x1.4617930ce285cp-3 0x1.e9ae9614cc112p+1 0x1.8db6d35ef00f8p+2 5 5 "
      "0x1.ed1cd17411b32p-2 0x1.c94a18c7b439ep-1]\n"
      "max_sigma_max_hull 8 [0x1.597eece44f8c8p+2 0x1.0ca9fab6a3f32p+3 0x1.7b5fa6db2c13cp-3 0x1.597eece44d692p+2 "
      "0x1.0ca9fab6a558cp+3 4 4 0x1.f80d0c9c24ce2p-1 0x1.19bad1096caf4p-4] [0x1.76404df2b7fb2p+2 0x1.0ad75a52efe9ap+3 "
      "0x1.5e39841864075p-3 0x1.76404df2b5c3dp+2 0x1.0ad75a52f1485p+3 3 3 0x1.3b42adb4d8161p-1 0x1.16b9e6cadd2b8p-4] "
      "[0x1.705c202a2fad1p+2 0x1.0a57e46e09136p+3 0x1.63d3719a846bap-3 0x1.705c202a2d7d4p+2 0x1.0a57e46e0a712p+3 4 4 "
      "0x1.3c674a9207817p-1 0x1.1fa4e7043443ap-4] [0x1.53eb106a9e628p+2 0x1.0a3b769fe3f3ep+3 0x1.81993fe1f17bfp-3 "
      "0x1.53eb106a9c42ep+2 0x1.0a3b769fe556ap+3 4 4 0x1.f9a1f8cbb8b27p-1 0x1.268a9873a6c03p-4] [0x1.56f32ba595ed8p+2 "
      "0x1.09a2ef77cfe1p+3 0x1.7e30a0b23a442p-3 0x1.56f32ba593cc2p+2 0x1.09a2ef77d1421p+3 4 4 0x1.f96b7566bcd77p-1 "
      "0x1.33ecb146a3b1dp-4] [0x1.52c8b3eab711dp+2 0x1.06e63ea7590cap+3 0x1.82e3bbf7d2bfbp-3 0x1.52c8b3eab4ffcp+2 "
      "0x1.06e63ea75a6a2p+3 3 3 0x1.f5ca5717fc807p-1 0x1.5479a9d86970bp-6] [0x1.53034331d5dd6p+2 0x1.068e0c7a3e188p+3 "
      "0x1.82a0e78eaab7p-3 0x1.53034331d3cb3p+2 0x1.068e0c7a3f75cp+3 6 5 0x1.f131a44a84d39p-1 0x0p+0] "
      "[0x1.5f6da2f91c04ap+2 0x1.067726078bc75p+3 0x1.74f82c69d866p-3 0x1.5f6da2f919e76p+2 0x1.067726078d1eap+3 4 4 "
      "0x1.3eace0537161dp-1 0x1.cf4da947730c7p-4]\n"
      "max_velocity 8 [0x1.ca6e31720309ap+1 0x1.564192b0ecf01p+2 0x1.215d9cf9e3135p-2 0x1.c4f693a3d728ep+1 "
      "0x1.6bae2a413bab5p+2 5 4 0x1.d3091a1b057d6p-2 0x1p+0] [0x1.c4f693a3da4b7p+1 0x1.4460a180e96efp+2 "
      "0x1.215d9cf9e3061p-2 0x1.c4f693a3d73dap+1 0x1.6bae2a413c283p+2 3 2 0x1.d83e47c3422dbp-2 0x1p+0] "
      "[0x1.ca5643b3ebbe5p+1 0x1.4e2a1fe03d9c6p+2 0x1.20fd1e32bdc88p-2 0x1.c58dd2f719e62p+1 0x1.5581d1a33b3a4p+2 4 4 "
      "0x1.9772f883075e6p-2 0x1.eaed465f7bbe6p-1] [0x1.c7883bd358e0bp+1 0x1.4f253ec945ef5p+2 0x1.20fd1e32bdb7ap-2 "
      "0x1.c58dd2f71a00ap+1 0x1.5a3be141c909bp+2 6 6 0x1.946f1d7e450bcp-2 0x1.ddc63dc75987cp-1] [0x1.c86821d21271cp+1 "
      "0x1.4fff0a3a313e4p+2 0x1.20fd1e32bda86p-2 0x1.c58dd2f71a188p+1 0x1.5681fc6523574p+2 6 5 0x1.b184ba668c97ap-2 "
      "0x1p+0] [0x1.ca7b9dc4ab165p+1 0x1.5a3af2657f22ap+2 0x1.201e6fbb7bf09p-2 0x1.c21d5e7fb7eccp+1 "
      "0x1.5a3be141c86d3p+2 4 4 0x1.90e59efba8991p-2 0x1.c9ab23143a2d9p-1] [0x1.c8884078d8ffdp+1 0x1.57de1b20be716p+2 "
      "0x1.1faef65fdf392p-2 0x1.c4f693a3d43f5p+1 0x1.6bae2a413b974p+2 5 4 0x1.f090b12c15762p-2 0x1p+0] "
      "[0x1.c21d5e7fbb105p+1 0x1.5a377ef08479dp+2 0x1.1f7257c274006p-2 0x1.c21d5e7fb7f7ap+1 0x1.5a3be141c8e9p+2 3 3 "
      "0x1.94a528c381799p-2 0x1.c5fe78c67a7dfp-1]\n"
      "raster 108 0x1.b5f046314025fp+19\n");
}
TEST(RegionEnumerationGolden, LogNuModelThreeTiles) {
  Expect(
      "tv_lognu 3", OnTheCorridor("tv_lognu", 3),
      "complete 1 regions 887 x_prime 237 ambiguous 3152 flip_sets 5944 precise 50 fallback 0 tiles 9\n"
      "sigma_min_lower 0x1.0cae260bd7ed8p+0 sigma_max_upper 0x1.077b68827c7aap+1 hull 0x1.1329d6a5b0543p+1\n"
      "velocity 0x1.c37ab72fbce72p-1 kappa 0x1.f2bc74e29e4c5p+0 jacobian_error 0x1.5103f11c1ec9dp-40\n"
      "areas 0x1.1513d94dddc0dp-2 0x1.757613591e767p-1\n"
      "sampled 4096 1108 0x1.0cae260bd8ec9p+0 0x1.077b68827bc81p+1 0x1.1329d6a5af972p+1 0x1.7f7726ff5e8ap-1 "
      "0x1.7f7726ff5e8ap+3\n"
      "min_sigma_min 8 [0x1.0cae260bd8ec7p+0 0x1.c574bb3c19d44p+0 0x1.603d8f93991ddp-1 0x1.0cae260bd8092p+0 "
      "0x1.d9b54e76a66adp+0 3 2 0x1.5555555555554p-2 0x1.72b6ccd22e269p-1] [0x1.0cae260bd8ec7p+0 0x1.c574bb3c19d44p+0 "
      "0x1.a6c34a94f23ecp-1 0x1.0cae260bd8092p+0 0x1.f1d010278802p+0 5 4 0x1.5555555555555p-2 0x1.722fc480987b6p-1] "
      "[0x1.0ceefd86bd2f1p+0 0x1.c25861e645a81p+0 0x1.a3c91fc368d98p-1 0x1.0cae260bd804fp+0 0x1.de31852557a65p+0 3 3 "
      "0x1.37ddb43ba3cp-2 0x1.7dc0c5b748fb2p-1] [0x1.0e7d45aa787b7p+0 0x1.dba4027699c11p+0 0x1.8c3932e9cb57ap-1 "
      "0x1.0e7d45aa7797ap+0 0x1.f1d0102787fcfp+0 4 4 0x1.2d63d284d1475p-2 0x1.778e4ff1851e3p-1] [0x1.0e9e85c12bd1ep+0 "
      "0x1.d8989b4d3f877p+0 0x1.920aed1f4a7cap-1 0x1.0e7d45aa766bp+0 0x1.077b68827c7aap+1 7 6 0x1.13f0b76e8dae8p-2 "
      "0x1.87633e2247cb8p-1] [0x1.0eea4477460cbp+0 0x1.afee4c04d5d1ep+0 0x1.7dde458feb2d1p-1 0x1.0cae260bd7fddp+0 "
      "0x1.d9b54e76a67a4p+0 4 3 0x1.5555555555554p-2 0x1.7edeef8797cb8p-1] [0x1.0eea4477460cbp+0 0x1.afee4c04d5d1ep+0 "
      "0x1.a63ef33d74f1bp-1 0x1.0cae260bd7fddp+0 0x1.c574bb3c1b073p+0 4 3 0x1.5555555555555p-2 0x1.72b6ccd22e269p-1] "
      "[0x1.0f69f0bf28f15p+0 0x1.ad3568a030aedp+0 0x1.a7d0c2c541dep-1 0x1.0cae260bd7f98p+0 0x1.db320496c8f4ap+0 4 4 "
      "0x1.3ebb5a59c4e05p-2 0x1.81d081412c2afp-1]\n"
      "max_sigma_max 8 [0x1.14cee085c3a9ep+0 0x1.077b68827bc81p+1 0x1.a769631e7df3cp-1 0x1.0e9e85c1294e3p+0 "
      "0x1.077b68827c6a7p+1 5 5 0x1.0257a857525a5p-2 0x1.89adfbea1d538p-1] [0x1.1004b1e8599ecp+0 0x1.05ec3781b4b91p+1 "
      "0x1.a63a3428078fdp-1 0x1.0e9e85c1296bep+0 0x1.077b68827c723p+1 4 3 0x1.ffd7071ff8c53p-3 0x1.842957d24041dp-1] "
      "[0x1.287a4ad750a4fp+0 0x1.0175bb17a5051p+1 0x1.5a1c5e37c3f0bp-1 0x1.264713e0581e4p+0 0x1.0175bb17a5a56p+1 3 3 "
      "0x1.066c08d6c369ap-2 0x1.9041f01b07cbep-1] [0x1.2699efd7fdc1dp+0 0x1.005a167dbd811p+1 0x1.90d3f919372cap-1 "
      "0x1.1444e7f77d438p+0 0x1.077b68827c727p+1 5 5 0x1.597614514167cp-3 0x1.94d46a91febb2p-1] [0x1.37aa5113246cfp+0 "
      "0x1.fb39c6aa83469p+0 0x1.7103ea0a4d585p-1 0x1.1e52015651553p+0 0x1.fb39c6aa84858p+0 3 3 0x1.de0c12d0c687cp-3 "
      "0x1.c3c50ce9e42dfp-1] [0x1.2be004d063b52p+0 0x1.fa9a931b9ba4cp+0 0x1.a93923040d43fp-1 0x1.1939360f7e1a2p+0 "
      "0x1.02e7b23b8e9bdp+1 6 5 0x1.8bc42e230978ap-3 0x1p+0] [0x1.365a8b3beb325p+0 0x1.f7d9fa347c95cp+0 "
      "0x1.7b86c72b33cb2p-1 0x1.2699efd7fb70ap+0 0x1.057c2e0f4cad4p+1 4 4 0x1.4da60572a509p-3 0x1.bb4492ac5b52ap-1] "
      "[0x1.2fed0db2fba07p+0 0x1.f7ba15dc552d6p+0 0x1.8767fee3a4b9cp-1 0x1.2130c6fcf6293p+0 0x1.f7ba15dc56687p+0 4 3 "
      "0x1.614a649f75234p-2 0x1.45a6db523cc4dp-1]\n"
      "max_sigma_max_hull 8 [0x1.22f4ee4558889p+0 0x1.1329d6a5af972p+1 0x1.ad7cf7fa3f297p-1 0x1.22f4ee45579a4p+0 "
      "0x1.1329d6a5b0404p+1 5 5 0x1.48bef882231fap-3 0x1.95eb12b0ba425p-1] [0x1.31234ffcae599p+0 0x1.0fa9dfd223e8fp+1 "
      "0x1.ad8ccc6972181p-1 0x1.31234ffcad69bp+0 0x1.0fa9dfd2248dep+1 3 3 0x1.3a567067cad18p-2 0x1.f2e51ec4d8cfbp-8] "
      "[0x1.2723911100612p+0 0x1.0f9f004011859p+1 0x1.bc1a4b4771853p-1 0x1.27239110ff71ap+0 0x1.0f9f0040122bdp+1 4 4 "
      "0x1.3526cd529e403p-2 0x1.18cd65cc89c7ap-6] [0x1.355ae342637b7p+0 0x1.0f53c931b35f7p+1 0x1.a7b1c57d27bc8p-1 "
      "0x1.355ae342628a7p+0 0x1.0f53c931b4069p+1 3 3 0x1.680ea8cec5d58p-4 0x1.50b880adc1d15p-1] [0x1.1f8de6f347385p+0 "
      "0x1.0f152852919cfp+1 0x1.9d7632c1466e6p-1 0x1.1f8de6f346506p+0 0x1.0f15285292436p+1 3 3 0x1.2bccb205c22dp-3 "
      "0x1.52af13f546017p-1] [0x1.294c5a1e384c7p+0 0x1.0ecb5bce9c18ap+1 0x1.afba82ce622cbp-1 0x1.294c5a1e375fp+0 "
      "0x1.0ecb5bce9cbf6p+1 5 4 0x1.35eea610b58bfp-4 0x1.5555555555555p-1] [0x1.294c5a1e384c7p+0 0x1.0ecb5bce9c18ap+1 "
      "0x1.b10d4e5ff53a9p-1 0x1.294c5a1e375fp+0 0x1.0ecb5bce9cbf6p+1 4 3 0x1.801b981d50ca7p-4 0x1.5555555555555p-1] "
      "[0x1.14675da80c42bp+0 0x1.0e3de268125a1p+1 0x1.b19d43bf2fef7p-1 0x1.14675da80b5dcp+0 0x1.0e3de26813004p+1 5 4 "
      "0x1.9827554cd1548p-4 0x1.59f1ef46fea0fp-1]\n"
      "max_velocity 8 [0x1.2ebbb22e09ec1p+0 0x1.72943ea7f4c34p+0 0x1.c37ab72fbce72p-1 0x1.225113a69f2f4p+0 "
      "0x1.98ffcd868e036p+0 7 6 0x1.d66a3e90a3ca6p-1 0x1p+0] [0x1.4720b5ea8aa8bp+0 0x1.7519e5a77d40bp+0 "
      "0x1.b08b7086954adp-1 0x1.2ebbb22e0842ap+0 0x1.7a4d0cb86736p+0 3 3 0x1.c6717c002355dp-1 0x1.d357b8eb00826p-1] "
      "[0x1.225113a6a0179p+0 0x1.7db754c429cfcp+0 0x1.ae855d1d5ef5ep-1 0x1.225113a69f389p+0 0x1.9d1efdf64c422p+0 4 3 "
      "0x1.853260df9db61p-1 0x1p+0] [0x1.19e003ce03f2dp+0 0x1.7d3c4fb028eaap+0 0x1.aced9747efca8p-1 "
      "0x1.0fd553ffc3a5ap+0 0x1.9d1efdf64c4c4p+0 4 3 0x1.7a1567f7d64fap-1 0x1p+0] [0x1.5879406cf20dep+0 "
      "0x1.7503601fc1851p+0 0x1.abc91fbd6acabp-1 0x1.2ebbb22e07f28p+0 0x1.7ae2f2c385f5ap+0 5 5 0x1.c1d1f737bd9bdp-1 "
      "0x1.c66a92e4ea415p-1] [0x1.10eefb988222cp+0 0x1.98560ece919acp+0 0x1.abbbf9f4e1cd9p-1 0x1.0fd553ffc3875p+0 "
      "0x1.a1037d984dec6p+0 4 3 0x1.72a96957bcb68p-1 0x1p+0] [0x1.1afbbd3bc7fap+0 0x1.98084264bede4p+0 "
      "0x1.ab8edfe18020dp-1 0x1.0fd553ffc380cp+0 0x1.a1037d984e401p+0 5 5 0x1.6c93ce90487bbp-1 0x1.f4439a6e8b4e7p-1] "
      "[0x1.15b2958b85825p+0 0x1.a1037d984c464p+0 0x1.ab35cbe141736p-1 0x1.10eefb9880776p+0 0x1.a1037d984d561p+0 4 3 "
      "0x1.6cd9d8b0067b7p-1 0x1p+0]\n"
      "raster 821 0x1.b57cc91d02e79p+20\n");
}

}  // namespace
}  // namespace diffeocert::verify
