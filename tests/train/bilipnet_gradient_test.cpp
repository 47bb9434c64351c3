// The differentiable BiLipNet: its forward pass against the core BiLipNet and
// the independent test vectors, its reverse mode against central differences
// for every raw parameter tensor.
#include <diffeocert/train/bilipnet_gradient.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>

#include "tests/train/train_test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::train {
namespace {

using train_testing::RandomParams;
using train_testing::TestVector;

// One raw parameter tensor: a name and an accessor for its entries.
struct Block {
  std::string name;
  int size;
  std::function<double&(BiLipNetParams&, int)> at;
};

std::vector<Block> Blocks(const BiLipNetParams& p) {
  std::vector<Block> b;
  for (size_t k = 0; k < p.uni.size(); ++k) {
    const std::string l = "uni_" + std::to_string(k) + ".";
    b.push_back({l + "W", static_cast<int>(p.uni[k].W.size()),
                 [k](BiLipNetParams& q, int i) -> double& { return q.uni[k].W.data()[i]; }});
    b.push_back({l + "a", 1, [k](BiLipNetParams& q, int) -> double& { return q.uni[k].a; }});
    b.push_back({l + "b", static_cast<int>(p.uni[k].b.size()),
                 [k](BiLipNetParams& q, int i) -> double& { return q.uni[k].b[i]; }});
  }
  for (size_t k = 0; k < p.mon.size(); ++k) {
    const std::string l = "mon_" + std::to_string(k) + ".";
    const MonLayerParams& m = p.mon[k];
    b.push_back(
        {l + "by", static_cast<int>(m.by.size()), [k](BiLipNetParams& q, int i) -> double& { return q.mon[k].by[i]; }});
    b.push_back({l + "Fq", static_cast<int>(m.Fq.size()),
                 [k](BiLipNetParams& q, int i) -> double& { return q.mon[k].Fq.data()[i]; }});
    b.push_back({l + "fq", 1, [k](BiLipNetParams& q, int) -> double& { return q.mon[k].fq; }});
    for (size_t j = 0; j < m.Fab.size(); ++j) {
      const std::string s = std::to_string(j);
      b.push_back({l + "Fab" + s, static_cast<int>(m.Fab[j].size()),
                   [k, j](BiLipNetParams& q, int i) -> double& { return q.mon[k].Fab[j].data()[i]; }});
      b.push_back({l + "fab" + s, 1, [k, j](BiLipNetParams& q, int) -> double& { return q.mon[k].fab[j]; }});
      b.push_back({l + "b" + s, static_cast<int>(m.b[j].size()),
                   [k, j](BiLipNetParams& q, int i) -> double& { return q.mon[k].b[j][i]; }});
    }
    if (p.variant == BiLipVariant::kLogMuLogTau) {
      b.push_back({l + "logmu", 1, [k](BiLipNetParams& q, int) -> double& { return q.mon[k].logmu; }});
      b.push_back({l + "logtau", 1, [k](BiLipNetParams& q, int) -> double& { return q.mon[k].logtau; }});
    } else {
      b.push_back({l + "lognu", 1, [k](BiLipNetParams& q, int) -> double& { return q.mon[k].lognu; }});
    }
  }
  return b;
}

// L(params) = sum(R .* g(X)) + 0.05 * sum(g(X).^2): a nonlinear function of y
// so the check also covers dy that depends on the point.
double Loss(const BiLipNetParams& p, const Eigen::MatrixXd& x, const Eigen::MatrixXd& r) {
  const Eigen::MatrixXd y = DifferentiableBiLipNet(p).Evaluate(x);
  return (r.array() * y.array()).sum() + 0.05 * y.squaredNorm();
}

void CheckAllGradients(const BiLipNetParams& p, uint64_t seed) {
  std::srand(static_cast<unsigned>(seed));
  const Eigen::MatrixXd x = 0.5 * (Eigen::MatrixXd::Random(2, 25).array() + 1.0);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Random(2, 25);
  const DifferentiableBiLipNet net(p);
  Tape tape;
  Eigen::MatrixXd y;
  net.Forward(x, &y, &tape);
  WeightGradient wg = net.ZeroWeightGradient();
  Eigen::MatrixXd dx;
  net.Backward(tape, r + 0.1 * y, &wg, &dx);
  BiLipNetParams grad = net.ParamGradient(wg);

  const double h = 1e-6;
  double worst = 0;
  for (const Block& b : Blocks(p)) {
    Eigen::VectorXd fd(b.size), an(b.size);
    for (int i = 0; i < b.size; ++i) {
      BiLipNetParams plus = p, minus = p;
      b.at(plus, i) += h;
      b.at(minus, i) -= h;
      fd[i] = (Loss(plus, x, r) - Loss(minus, x, r)) / (2 * h);
      an[i] = b.at(grad, i);
    }
    ASSERT_GT(an.norm(), 0) << b.name << ": zero gradient (test would be vacuous)";
    const double rel = (fd - an).norm() / an.norm();
    worst = std::max(worst, rel);
    EXPECT_LT(rel, 1e-5) << b.name << ": analytic " << an.transpose() << " vs central differences " << fd.transpose();
  }
  ::testing::Test::RecordProperty("worst_relative_error", std::to_string(worst));
  std::printf("worst relative error over all parameter tensors: %.3g\n", worst);
  // dL/dx too.
  Eigen::MatrixXd fdx(2, x.cols());
  for (int i = 0; i < x.size(); ++i) {
    Eigen::MatrixXd xp = x, xm = x;
    xp.data()[i] += h;
    xm.data()[i] -= h;
    fdx.data()[i] = (Loss(p, xp, r) - Loss(p, xm, r)) / (2 * h);
  }
  EXPECT_LT((fdx - dx).norm() / dx.norm(), 1e-5);
}

TEST(BiLipNetGradientTest, EveryParameterTensorMatchesCentralDifferences) {
  CheckAllGradients(RandomParams(2, {4, 3}, 12), 12);
}

TEST(BiLipNetGradientTest, LogNuVariantAndUnevenUnitsMatchCentralDifferences) {
  CheckAllGradients(RandomParams(2, {3, 5, 2}, 11, BiLipVariant::kLogNuTau), 11);
}

TEST(BiLipNetGradientTest, FlattenRoundTripsInParameterCountOrder) {
  BiLipNetParams p = RandomParams(3, {4, 3}, 3);
  const Eigen::VectorXd flat = FlattenParams(p);
  EXPECT_EQ(flat.size(), p.ParameterCount());
  BiLipNetParams q = RandomParams(3, {4, 3}, 4);
  UnflattenParams(flat, &q);
  EXPECT_EQ(FlattenParams(q), flat);
}

TEST(BiLipNetGradientTest, BackwardAccumulatesOverBatches) {
  // Gradient of two half batches == gradient of the whole batch.
  const BiLipNetParams p = RandomParams(2, {4, 3}, 5);
  const DifferentiableBiLipNet net(p);
  const Eigen::MatrixXd x = Eigen::MatrixXd::Random(2, 10), dy = Eigen::MatrixXd::Random(2, 10);
  WeightGradient whole = net.ZeroWeightGradient(), halves = net.ZeroWeightGradient();
  Tape t;
  Eigen::MatrixXd y;
  net.Forward(x, &y, &t);
  net.Backward(t, dy, &whole);
  for (int h = 0; h < 2; ++h) {
    net.Forward(x.middleCols(5 * h, 5), &y, &t);
    net.Backward(t, dy.middleCols(5 * h, 5), &halves);
  }
  const Eigen::VectorXd a = FlattenParams(net.ParamGradient(whole));
  const Eigen::VectorXd b = FlattenParams(net.ParamGradient(halves));
  EXPECT_LT((a - b).norm(), 1e-12 * a.norm());
}

TEST(BiLipNetGradientTest, ForwardEqualsCoreBiLipNet) {
  for (uint64_t seed : {1, 2, 3}) {
    const BiLipNetParams p =
        RandomParams(3, {6, 4}, seed, seed == 2 ? BiLipVariant::kLogNuTau : BiLipVariant::kLogMuLogTau);
    const Eigen::MatrixXd x = Eigen::MatrixXd::Random(2, 200);
    Eigen::MatrixXd y_core;
    BiLipNet(p).Evaluate(x, &y_core);
    const Eigen::MatrixXd y = DifferentiableBiLipNet(p).Evaluate(x);
    EXPECT_LT((y - y_core).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, y_core.cwiseAbs().maxCoeff()));
  }
}

TEST(BiLipNetGradientTest, ForwardMatchesTestVectors) {
  for (const std::string name : {"tv_small", "tv_uneven", "tv_lognu", "tv_paper_size"}) {
    const nlohmann::json expected = nlohmann::json::parse(ReadFileToString(TestVector(name + ".json")));
    const BiLipNetParams p = BiLipNetParams::FromTensorFile(ReadSafetensors(TestVector(name + ".safetensors")), name);
    const auto& pts = expected["points"];
    Eigen::MatrixXd x(2, pts.size());
    for (size_t i = 0; i < pts.size(); ++i)
      for (int r = 0; r < 2; ++r) x(r, i) = pts[i][r].get<double>();
    const DifferentiableBiLipNet net(p, /*parallel=*/true);
    const Eigen::MatrixXd y = net.Evaluate(x);
    Eigen::MatrixXd y_core;
    BiLipNet(p).Evaluate(x, &y_core);
    double worst = 0, worst_core = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d g(expected["g"][i][0].get<double>(), expected["g"][i][1].get<double>());
      worst = std::max(worst, (y.col(i) - g).norm() / g.norm());
      worst_core = std::max(worst_core, (y.col(i) - y_core.col(i)).norm() / std::max(1.0, g.norm()));
    }
    EXPECT_LT(worst, 1e-9) << name;
    EXPECT_LT(worst_core, 1e-12) << name;
    EXPECT_NEAR(StructuralMu(p) / expected["structural_mu"].get<double>(), 1.0, 1e-12) << name;
    EXPECT_NEAR(StructuralNu(p) / expected["structural_nu"].get<double>(), 1.0, 1e-12) << name;
  }
}

TEST(BiLipNetGradientTest, CayleyMapIsOrthonormalInBothOrientations) {
  for (auto [m, n] : {std::pair{5, 3}, std::pair{3, 5}, std::pair{4, 4}}) {
    const Eigen::MatrixXd F = Eigen::MatrixXd::Random(m, n);
    const CayleyMap c = CayleyMap::Compute(F, 1.3 * F.norm());
    const Eigen::MatrixXd gram =
        m >= n ? Eigen::MatrixXd(c.C().transpose() * c.C()) : Eigen::MatrixXd(c.C() * c.C().transpose());
    EXPECT_LT((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).norm(), 1e-13);
  }
}

}  // namespace
}  // namespace diffeocert::train
