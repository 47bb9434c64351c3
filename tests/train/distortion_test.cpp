// Gradients through the Jacobian (reverse mode through forward tangents):
// the tangent pass against the core engine's Jacobian and central
// differences, and the distortion penalty and demonstration loss against
// central differences over every raw parameter.
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>

#include "tests/train/train_test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/portable_random.h>
#include <diffeocert/train/bilipnet_gradient.h>
#include <diffeocert/train/loss.h>

namespace diffeocert::train {
namespace {

using train_testing::RandomParams;

Eigen::MatrixXd RandomPoints(int n, uint64_t seed, double lo = 0.0, double hi = 1.0) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd x(2, n);
  for (int i = 0; i < x.size(); ++i) x.data()[i] = UniformIn(rng, lo, hi);
  return x;
}

// Value and analytic gradient (flat, FlattenParams order) of a function of the parameters.
using ValueAndGradient = std::function<double(const BiLipNetParams&, Eigen::VectorXd* grad)>;

// Largest relative error of the analytic gradient against central
// differences, per raw parameter tensor group (the whole flat vector here).
double RelativeGradientError(const BiLipNetParams& p, const ValueAndGradient& f, double* norm_out = nullptr) {
  Eigen::VectorXd an;
  f(p, &an);
  const Eigen::VectorXd theta = FlattenParams(p);
  Eigen::VectorXd fd(theta.size());
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    BiLipNetParams plus = p, minus = p;
    Eigen::VectorXd t = theta;
    t[i] += h;
    UnflattenParams(t, &plus);
    t[i] -= 2 * h;
    UnflattenParams(t, &minus);
    fd[i] = (f(plus, nullptr) - f(minus, nullptr)) / (2 * h);
  }
  if (norm_out) *norm_out = an.norm();
  return (fd - an).norm() / an.norm();
}

TEST(TangentTest, ForwardTangentsAreTheCoreJacobian) {
  for (uint64_t seed : {1, 2}) {
    const BiLipNetParams p =
        RandomParams(3, {6, 4}, seed, seed == 2 ? BiLipVariant::kLogNuTau : BiLipVariant::kLogMuLogTau);
    const Eigen::MatrixXd x = RandomPoints(100, seed);
    Eigen::MatrixXd y, J, y_core, J_core;
    DifferentiableBiLipNet(p).EvaluateWithJacobian(x, &y, &J);
    BiLipNet(p).EvaluateWithJacobian(x, &y_core, &J_core);
    // The trainer runs the engine's own layers on the engine's own weights.
    EXPECT_EQ(y, y_core);
    EXPECT_EQ(J, J_core);
    // And the Jacobian is the derivative (central differences, away from kinks).
    const double h = 1e-7;
    for (int c = 0; c < 2; ++c) {
      Eigen::MatrixXd xp = x, xm = x;
      xp.row(c).array() += h;
      xm.row(c).array() -= h;
      const Eigen::MatrixXd fd =
          (DifferentiableBiLipNet(p).Evaluate(xp) - DifferentiableBiLipNet(p).Evaluate(xm)) / (2 * h);
      int close = 0;
      for (int i = 0; i < x.cols(); ++i)
        close += (fd.col(i) - J.block(2 * c, i, 2, 1)).norm() <= 1e-6 * std::max(1.0, fd.col(i).norm());
      EXPECT_GE(close, 95) << "column " << c;  // a few points may sit within h of a kink
    }
  }
}

TEST(TangentTest, ReverseModeThroughTangentsMatchesCentralDifferences) {
  // L = sum(R .* [g(x) | G t1 | G t2]) + 0.05 |.|^2 with arbitrary tangents.
  for (auto variant : {BiLipVariant::kLogMuLogTau, BiLipVariant::kLogNuTau}) {
    const BiLipNetParams p = RandomParams(2, {4, 3}, 21, variant);
    const int N = 12;
    Eigen::MatrixXd in(2, 3 * N);
    in.leftCols(N) = RandomPoints(N, 5);
    in.rightCols(2 * N) = RandomPoints(2 * N, 6, -1.0, 1.0);
    const Eigen::MatrixXd R = RandomPoints(3 * N, 7, -1.0, 1.0);
    auto f = [&](const BiLipNetParams& q, Eigen::VectorXd* grad) {
      const DifferentiableBiLipNet net(q);
      Tape tape;
      Eigen::MatrixXd out;
      net.Forward(in, N, &out, &tape);
      const double value = (R.array() * out.array()).sum() + 0.05 * out.squaredNorm();
      if (grad) {
        WeightGradient wg = net.ZeroWeightGradient();
        net.Backward(tape, R + 0.1 * out, &wg);
        *grad = FlattenParams(net.ParamGradient(wg));
      }
      return value;
    };
    const double err = RelativeGradientError(p, f);
    std::printf("tangent reverse mode, relative error %.3g\n", err);
    EXPECT_LT(err, 1e-6);
  }
}

TEST(DistortionTest, SingularValuesOfTwoByTwoMatchSvd) {
  std::mt19937_64 rng(3);
  for (int t = 0; t < 50; ++t) {
    Eigen::Matrix2d G;
    for (int i = 0; i < 4; ++i) G.data()[i] = UniformIn(rng, -2, 2);
    double smax, smin;
    SingularValues2x2(G(0, 0), G(0, 1), G(1, 0), G(1, 1), &smax, &smin);
    const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G);
    EXPECT_NEAR(smax, svd.singularValues()[0], 1e-13);
    EXPECT_NEAR(smin, svd.singularValues()[1], 1e-13);
  }
}

TEST(DistortionTest, PenaltyGradientMatchesCentralDifferences) {
  for (auto variant : {BiLipVariant::kLogMuLogTau, BiLipVariant::kLogNuTau}) {
    const BiLipNetParams p = RandomParams(2, {5, 4}, 31, variant);
    const Eigen::MatrixXd x = RandomPoints(40, 8);
    // A tight target, so that both hinges are active at many points.
    const double target = 1.5;
    auto f = [&](const BiLipNetParams& q, Eigen::VectorXd* grad) {
      const DifferentiableBiLipNet net(q);
      if (!grad) return DistortionPenalty(net, x, target, nullptr, false);
      WeightGradient wg = net.ZeroWeightGradient();
      const double v = DistortionPenalty(net, x, target, &wg, false);
      *grad = FlattenParams(net.ParamGradient(wg));
      return v;
    };
    ASSERT_GT(f(p, nullptr), 1e-3);  // not vacuous
    const double err = RelativeGradientError(p, f);
    std::printf("distortion penalty, relative error %.3g\n", err);
    EXPECT_LT(err, 1e-5);
    // Zero (and a zero gradient) when the target is generous.
    const DifferentiableBiLipNet net(p);
    WeightGradient wg = net.ZeroWeightGradient();
    EXPECT_EQ(DistortionPenalty(net, x, 1e12, &wg, false), 0.0);
    EXPECT_EQ(FlattenParams(net.ParamGradient(wg)).norm(), 0.0);
  }
}

TEST(DistortionTest, PenaltyIsTheBandViolationOfTheSampledSingularValues) {
  // Independent evaluation from the core engine's Jacobian and Eigen's SVD.
  const BiLipNetParams p = RandomParams(3, {6, 4}, 41);
  const Eigen::MatrixXd x = RandomPoints(30, 9);
  Eigen::MatrixXd y, J;
  BiLipNet(p).EvaluateWithJacobian(x, &y, &J);
  std::vector<double> lmax, lmin;
  double mean = 0;
  for (int i = 0; i < x.cols(); ++i) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(i).data());
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(G).singularValues();
    lmax.push_back(std::log(s[0]));
    lmin.push_back(std::log(s[1]));
    mean += 0.5 * (lmax.back() + lmin.back()) / x.cols();
  }
  const double target = 2.0, h = 0.5 * std::log(target);
  double expected = 0;
  for (size_t i = 0; i < lmax.size(); ++i) {
    const double a = std::max(lmax[i] - mean - h, 0.0), b = std::max(mean - lmin[i] - h, 0.0);
    expected += (a * a + b * b) / x.cols();
  }
  ASSERT_GT(expected, 0);
  EXPECT_NEAR(DistortionPenalty(DifferentiableBiLipNet(p), x, target, nullptr, false), expected, 1e-12 * expected);
}

TEST(DemonstrationTest, LossGradientMatchesCentralDifferences) {
  const BiLipNetParams p = RandomParams(2, {5, 4}, 51);
  Demonstrations d;
  d.start = RandomPoints(30, 10);
  d.goal = RandomPoints(30, 11);
  d.direction = RandomPoints(30, 12, -1, 1);
  for (int i = 0; i < d.size(); ++i) d.direction.col(i).normalize();
  auto f = [&](const BiLipNetParams& q, Eigen::VectorXd* grad) {
    const DifferentiableBiLipNet net(q);
    if (!grad) return DemonstrationLoss(net, d, nullptr, false);
    WeightGradient wg = net.ZeroWeightGradient();
    const double v = DemonstrationLoss(net, d, &wg, false);
    *grad = FlattenParams(net.ParamGradient(wg));
    return v;
  };
  const double v = f(p, nullptr);
  EXPECT_GT(v, 0.05);
  EXPECT_LT(v, 2.0);
  const double err = RelativeGradientError(p, f);
  std::printf("demonstration loss, relative error %.3g\n", err);
  EXPECT_LT(err, 1e-5);
  // Independent value: 1 - cos(G u, g(x*) - g(x)) from the core engine.
  Eigen::MatrixXd y, J, ys;
  const BiLipNet core(p);
  core.EvaluateWithJacobian(d.start, &y, &J);
  core.Evaluate(d.goal, &ys);
  double expected = 0;
  for (int i = 0; i < d.size(); ++i) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(i).data());
    const Eigen::Vector2d a = G * d.direction.col(i), b = ys.col(i) - y.col(i);
    expected += (1 - a.dot(b) / (a.norm() * b.norm())) / d.size();
  }
  EXPECT_NEAR(v, expected, 1e-12);
}

}  // namespace
}  // namespace diffeocert::train
