// The effective BiLipNet weights are built once (src/bilipnet.h:
// MakeUniLayer, MakeMonLayer / ComposeMonLayer) and used three ways: by the
// forward engine, by the trainer (which differentiates them), and by the
// certificates' rounding bounds (verify/weight_error.cpp, which re-derives
// them independently). Checked against each other here, weight by weight,
// not only through the forward pass:
//  - the trainer's weights are the engine's, bit for bit;
//  - an independent long-double build of every weight (src/cayley.h at long
//    double, products in long double) is within weight_error's proved bound
//    of the engine's double weights, and that bound is small.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>

#include "tests/train/train_test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/cayley.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/bilipnet_gradient.h>
#include <diffeocert/verify/weight_error.h>

namespace diffeocert::train {
namespace {

using Ld = long double;
using MatLd = MatrixX<Ld>;
using train_testing::RandomParams;
using train_testing::TestVector;

// ||A - B||_2 for a double A and a long-double B (the difference is tiny, so
// its SVD in double is accurate).
double SpectralDistance(const Eigen::MatrixXd& a, const MatLd& b) {
  const Eigen::MatrixXd d = (a.cast<Ld>() - b).cast<double>();
  if (d.size() == 0) return 0;
  return Eigen::JacobiSVD<Eigen::MatrixXd>(d).singularValues()(0);
}

std::vector<BiLipNetParams> Models() {
  std::vector<BiLipNetParams> m;
  for (const std::string name : {"tv_small", "tv_uneven", "tv_lognu"})
    m.push_back(BiLipNetParams::FromTensorFile(ReadSafetensors(TestVector(name + ".safetensors")), name));
  // Random models as a file stores them (float32 values: weight_error's
  // error-free checks assume the users' float32 parameters).
  for (BiLipNetParams p : {RandomParams(3, {6, 4, 5}, 17), RandomParams(2, {7}, 18, BiLipVariant::kLogNuTau)}) {
    UnflattenParams(FlattenParams(p).cast<float>().cast<double>(), &p);
    p.tau = static_cast<float>(p.tau);
    m.push_back(p);
  }
  return m;
}

TEST(EffectiveWeightsTest, TrainerUsesTheEnginesWeightsBitForBit) {
  for (const BiLipNetParams& p : Models()) {
    const BiLipNet engine(p);
    const DifferentiableBiLipNet trainer(p, /*parallel=*/true);
    for (int k = 0; k <= engine.depth(); ++k) {
      EXPECT_EQ(trainer.uni_weights()[k].layer.R, engine.uni_layers()[k].R) << k;
      EXPECT_EQ(trainer.uni_weights()[k].layer.b, engine.uni_layers()[k].b) << k;
    }
    for (int k = 0; k < engine.depth(); ++k) {
      const MonLayer& a = trainer.mon_weights()[k].layer;
      const MonLayer& b = engine.mon_layers()[k];
      EXPECT_EQ(a.mu, b.mu);
      EXPECT_EQ(a.nu, b.nu);
      EXPECT_EQ(a.QT, b.QT);
      ASSERT_EQ(a.ABT.size(), b.ABT.size());
      for (size_t j = 0; j < a.ABT.size(); ++j) {
        EXPECT_EQ(a.ABT[j], b.ABT[j]);
        EXPECT_EQ(a.C[j], b.C[j]);
      }
      EXPECT_EQ(a.S, b.S);
      EXPECT_EQ(a.U, b.U);
      EXPECT_EQ(a.V, b.V);
      // The trainer's c1, c2 are U = c1 S^T and V = c2 S exactly.
      EXPECT_EQ(a.U, Eigen::MatrixXd(trainer.mon_weights()[k].c1 * a.S.transpose()));
      EXPECT_EQ(a.V, Eigen::MatrixXd(trainer.mon_weights()[k].c2 * a.S));
    }
  }
}

TEST(EffectiveWeightsTest, IndependentLongDoubleWeightsAreWithinTheProvedBounds) {
  double worst_ratio = 0;
  for (const BiLipNetParams& p : Models()) {
    const BiLipNet engine(p);
    const verify::WeightErrorBounds bounds = verify::BoundWeightErrors(engine);
    EXPECT_LT(bounds.max_error, 1e-12);
    for (int k = 0; k <= engine.depth(); ++k) {
      const MatLd R = ScaledCayley<Ld>(p.uni[k].W.cast<Ld>(), static_cast<Ld>(p.uni[k].a));
      const double d = SpectralDistance(engine.uni_layers()[k].R, R);
      EXPECT_LE(d, bounds.uni[k].R) << "uni_" << k;
      worst_ratio = std::max(worst_ratio, d / bounds.uni[k].R);
    }
    for (int k = 0; k < engine.depth(); ++k) {
      const MonLayerParams& m = p.mon[k];
      const MonLayer& L = engine.mon_layers()[k];
      Ld mu, nu;
      if (p.variant == BiLipVariant::kLogMuLogTau) {
        mu = std::exp(static_cast<Ld>(m.logmu));
        nu = mu * std::exp(static_cast<Ld>(m.logtau));
      } else {
        nu = std::exp(static_cast<Ld>(m.lognu));
        mu = nu / std::pow(static_cast<Ld>(p.tau), 1.0L / p.depth());
      }
      const Ld gam = nu - mu;
      const MatLd QT = ScaledCayley<Ld>(m.Fq.cast<Ld>(), static_cast<Ld>(m.fq));
      MatLd S(QT.rows(), QT.cols());
      MatLd AT_prev;
      for (size_t j = 0; j < p.units.size(); ++j) {
        const int nj = p.units[j], off = L.offsets[j];
        const MatLd ABT = ScaledCayley<Ld>(m.Fab[j].cast<Ld>(), static_cast<Ld>(m.fab[j]));
        const MatLd AT = ABT.topRows(nj);
        MatLd ST = QT.middleCols(off, nj) * AT;
        if (j > 0) {
          const int np = p.units[j - 1];
          const MatLd BT = ABT.bottomRows(np);
          ST -= QT.middleCols(L.offsets[j - 1], np) * BT;
          const MatLd C = Ld(2) * BT.transpose() * AT_prev;
          const double d = SpectralDistance(L.C[j], C);
          EXPECT_LE(d, bounds.mon[k].C[j]) << "mon_" << k << ".C" << j;
          worst_ratio = std::max(worst_ratio, d / bounds.mon[k].C[j]);
        }
        S.middleCols(off, nj) = ST;
        AT_prev = AT;
      }
      const MatLd U = std::sqrt(2 * gam) * S.transpose();
      const MatLd V = std::sqrt(gam / 2) * S;
      const double du = SpectralDistance(L.U, U), dv = SpectralDistance(L.V, V);
      EXPECT_LE(du, bounds.mon[k].U) << "mon_" << k << ".U";
      EXPECT_LE(dv, bounds.mon[k].V) << "mon_" << k << ".V";
      EXPECT_LE(std::fabs(static_cast<Ld>(L.mu) - mu), static_cast<Ld>(bounds.mon[k].mu));
      worst_ratio = std::max({worst_ratio, du / bounds.mon[k].U, dv / bounds.mon[k].V});
    }
  }
  // The bounds are upper bounds, not wild ones.
  std::printf("largest (independent distance / proved bound) over all weights: %.3g\n", worst_ratio);
  EXPECT_GT(worst_ratio, 1e-3);
}

}  // namespace
}  // namespace diffeocert::train
