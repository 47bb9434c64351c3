// Flips of ambiguous units (verify/flip_sets.cpp): the flipped layer
// Jacobian against the closed form of a monotone layer with one and with two
// sublayers (J = mu I + V D (...) U, worked out by hand for each flipped
// pattern). The flip sets' bounds on real cells are checked through the
// finisher's numbers (region_finisher_test.cpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <diffeocert/verify/flip_sets_internal.h>

namespace diffeocert::verify::regions {
namespace {

TEST(FlipSets, OneFlipRemovesOrAddsTheUnitsRankOneTerm) {
  // One sublayer of two units, both on: J = mu I + V U (D = I).
  Eigen::Matrix2d U, V;
  U << 0.8, -0.3, 0.2, 0.9;
  V << 0.5, 0.1, -0.4, 0.7;
  const double mu = 0.6;
  LayerJacobian layer;
  layer.J = mu * Eigen::Matrix2d::Identity() + V * U;
  layer.error = 1e-12;
  std::vector<Ambiguous> amb(2);
  for (int q = 0; q < 2; ++q) {
    amb[q].on = true;
    amb[q].r = U.row(q);  // d pre_q / d input
    amb[q].s = V.col(q);  // output response to z_q += 1
    amb[q].r_error = amb[q].s_error = 1e-13;
  }
  const std::vector<Region::Cross> cross;
  // Unit 1 off: D = diag(1, 0).
  Eigen::Matrix2d D1 = Eigen::Vector2d(1, 0).asDiagonal();
  const Approx2 f1 = FlippedLayer(layer, amb, cross, {1});
  const Eigen::Matrix2d expect1 = mu * Eigen::Matrix2d::Identity() + V * D1 * U;
  EXPECT_LE((f1.m - expect1).norm(), 1e-15);
  EXPECT_GE(f1.e, layer.error);
  EXPECT_LE(f1.e, 1e-11);
  // Both off: mu I.
  const Approx2 f01 = FlippedLayer(layer, amb, cross, {0, 1});
  EXPECT_LE((f01.m - mu * Eigen::Matrix2d::Identity()).norm(), 1e-15);
  // A unit off in the baseline turned on.
  amb[0].on = false;
  layer.J = mu * Eigen::Matrix2d::Identity() + V * Eigen::Vector2d(0, 1).asDiagonal() * U;
  const Approx2 f0 = FlippedLayer(layer, amb, cross, {0});
  EXPECT_LE((f0.m - (mu * Eigen::Matrix2d::Identity() + V * U)).norm(), 1e-15);
}

TEST(FlipSets, AFlipInAnEarlierSublayerReachesTheLaterOnesThroughC) {
  // Two sublayers of one unit each: pre_0 = u0 y + b0, pre_1 = u1 y + c z_0 + b1,
  // out = mu y + v0 z_0 + v1 z_1. Both on: J = mu I + v0 u0 + v1 (u1 + c u0).
  const Eigen::RowVector2d u0(0.7, -0.2), u1(0.3, 0.5);
  const Eigen::Vector2d v0(0.4, 0.1), v1(-0.2, 0.6);
  const double c = 0.9, mu = 0.5;
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  LayerJacobian layer;
  layer.J = mu * I + v0 * u0 + v1 * (u1 + c * u0);
  std::vector<Ambiguous> amb(2);
  amb[0].on = amb[1].on = true;
  amb[0].r = u0;
  amb[0].s = v0 + v1 * c;  // z_0 += 1 moves z_1 by c (unit 1 on)
  amb[1].r = u1 + c * u0;  // through z_0 (on)
  amb[1].s = v1;
  amb[1].cross_begin = 0;
  amb[1].cross_end = 1;
  const std::vector<Region::Cross> cross = {{0, c, 0.0}};  // d pre_1 / d z_0
  // Unit 0 off: J = mu I + v1 u1 (z_0 = 0 no longer feeds pre_1).
  EXPECT_LE((FlippedLayer(layer, amb, cross, {0}).m - (mu * I + v1 * u1)).norm(), 1e-15);
  // Unit 1 off: J = mu I + v0 u0.
  EXPECT_LE((FlippedLayer(layer, amb, cross, {1}).m - (mu * I + v0 * u0)).norm(), 1e-15);
  // Both off: mu I (the cross term must not count twice).
  EXPECT_LE((FlippedLayer(layer, amb, cross, {0, 1}).m - mu * I).norm(), 1e-15);
}

}  // namespace
}  // namespace diffeocert::verify::regions
