// The BiLipNet against the independent test vectors (../shared/testvectors).
#include <diffeocert/src/bilipnet.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Dense>

#include "tests/support/test_support.h"
#include <diffeocert/src/cayley.h>

namespace diffeocert {
namespace {

using testing::JsonPoints;
using testing::ReadJson;
using testing::TestVector;

class TestVectorTest : public ::testing::TestWithParam<std::string> {};

TEST_P(TestVectorTest, ForwardJacobianAndStructureMatch) {
  const std::string name = GetParam();
  const auto expected = ReadJson(TestVector(name + ".json"));
  const auto net = BiLipNet::Load(TestVector(name + ".safetensors"));

  EXPECT_EQ(net->depth(), expected["depth"].get<int>());
  EXPECT_EQ(net->params().units, expected["units"].get<std::vector<int>>());
  EXPECT_EQ(VariantName(net->params().variant), expected["variant"].get<std::string>());
  EXPECT_NEAR(net->structural_bounds()->mu / expected["structural_mu"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(net->structural_bounds()->nu / expected["structural_nu"].get<double>(), 1.0, 1e-12);

  const PointBatch x = JsonPoints(expected["points"]);
  PointBatch y, y_only;
  Eigen::MatrixXd J;
  net->EvaluateWithJacobian(x, &y, &J);
  net->Evaluate(x, &y_only);
  double worst_g = 0, worst_j = 0;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const auto& gi = expected["g"][i];
    Eigen::Vector2d g_ref(gi[0].get<double>(), gi[1].get<double>());
    worst_g = std::max(worst_g, (y.col(i) - g_ref).norm() / g_ref.norm());
    EXPECT_EQ(y.col(i), y_only.col(i)) << "Jacobian path changed the primal at point " << i;
    Eigen::Matrix2d J_ref;
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) J_ref(r, c) = expected["jacobian"][i][r][c].get<double>();
    const Eigen::Map<const Eigen::Matrix2d> Ji(J.col(i).data());
    worst_j = std::max(worst_j, (Ji - J_ref).norm() / J_ref.norm());
  }
  EXPECT_LT(worst_g, 1e-9) << name;
  EXPECT_LT(worst_j, 1e-9) << name;
  RecordProperty("worst_relative_g_error", std::to_string(worst_g));
}

INSTANTIATE_TEST_SUITE_P(AllModels, TestVectorTest,
                         ::testing::Values("tv_small", "tv_lognu", "tv_uneven", "tv_paper_size"));

TEST(BiLipNetTest, JacobianSingularValuesWithinStructuralBounds) {
  // The construction promises mu_g <= sigma(G(x)) <= nu_g everywhere.
  const auto net = BiLipNet::Load(TestVector("tv_uneven.safetensors"));
  const PointBatch x = PointBatch::Random(2, 500);
  PointBatch y;
  Eigen::MatrixXd J;
  net->EvaluateWithJacobian(x, &y, &J);
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const Eigen::Map<const Eigen::Matrix2d> Ji(J.col(i).data());
    const Eigen::Vector2d s = Ji.jacobiSvd().singularValues();
    EXPECT_GE(s(1), net->structural_bounds()->mu * (1 - 1e-12));
    EXPECT_LE(s(0), net->structural_bounds()->nu * (1 + 1e-12));
  }
}

TEST(BiLipNetTest, CayleyHasOrthonormalColumnsInBothOrientations) {
  for (auto [m, n] : {std::pair{5, 3}, std::pair{3, 5}, std::pair{4, 4}}) {
    const Eigen::MatrixXd W = Eigen::MatrixXd::Random(m, n);
    const Eigen::MatrixXd Q = Cayley<double>(W);
    ASSERT_EQ(Q.rows(), m);
    ASSERT_EQ(Q.cols(), n);
    const Eigen::MatrixXd gram = m >= n ? Eigen::MatrixXd(Q.transpose() * Q) : Eigen::MatrixXd(Q * Q.transpose());
    EXPECT_LT((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).norm(), 1e-13);
  }
  const auto net = BiLipNet::Load(TestVector("tv_small.safetensors"));
  for (const auto& u : net->uni_layers())
    EXPECT_LT((u.R.transpose() * u.R - Eigen::MatrixXd::Identity(2, 2)).norm(), 1e-13);
}

TEST(BiLipNetTest, TensorNamesWithSlashesAndWithoutPrefixesLoadTheSameModel) {
  TensorFile file = ReadSafetensors(TestVector("tv_small.safetensors"));
  TensorFile renamed;
  renamed.metadata = file.metadata;
  for (auto& [name, t] : file.tensors) {
    std::string short_name = name.substr(std::string("params.BiLipBlock.").size());
    for (char& c : short_name)
      if (c == '.') c = '/';
    renamed.tensors[short_name] = t;
  }
  BiLipNet a(BiLipNetParams::FromTensorFile(file, "a"));
  BiLipNet b(BiLipNetParams::FromTensorFile(renamed, "b"));
  const PointBatch x = PointBatch::Random(2, 10);
  PointBatch ya, yb;
  a.Evaluate(x, &ya);
  b.Evaluate(x, &yb);
  EXPECT_EQ(ya, yb);
}

TEST(BiLipNetTest, LargeBatchesMatchSmallOnes) {
  // Chunked, threaded evaluation must not change any number.
  const auto net = BiLipNet::Load(TestVector("tv_uneven.safetensors"));
  const PointBatch x = PointBatch::Random(2, 3000);
  PointBatch y_all, y_one;
  net->Evaluate(x, &y_all);
  for (Eigen::Index i : {0, 255, 256, 1777, 2999}) {
    net->Evaluate(PointBatch(x.col(i)), &y_one);
    EXPECT_LT((y_all.col(i) - y_one.col(0)).norm(), 1e-14 * (1 + y_one.norm()));
  }
}

// The same batch gives the same bits whatever the thread count and run:
// products over a chunk round with the chunk's width, so the chunks must not
// follow the scheduler (eval's Jacobians of tv_paper_size differed between
// runs in the last bit, 5 results in 6 runs, before the loops split deterministically).
TEST(BiLipNetTest, BatchResultsDoNotDependOnThreadsOrScheduling) {
  // 50,000 points: with the default partitioner every run of 3 differed here.
  const auto net = BiLipNet::Load(TestVector("tv_uneven.safetensors"));
  const PointBatch x = (PointBatch::Random(2, 50000).array() * 0.5 + 0.5).matrix();
  PointBatch y_ref, v_ref;
  Eigen::MatrixXd J_ref;
  {
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    net->EvaluateWithJacobian(x, &y_ref, &J_ref);
    net->Evaluate(x, &v_ref);
  }
  for (int run = 0; run < 3; ++run) {
    PointBatch y, v;
    Eigen::MatrixXd J;
    net->EvaluateWithJacobian(x, &y, &J);
    net->Evaluate(x, &v);
    EXPECT_TRUE(y == y_ref) << run;
    EXPECT_TRUE(J == J_ref) << run << ": largest difference " << (J - J_ref).cwiseAbs().maxCoeff();
    EXPECT_TRUE(v == v_ref) << run;
  }
}

TEST(BiLipNetTest, ResultsDoNotDependOnTheCpusCacheSizes) {
  // Eigen blocks products by the cache sizes CPUID reports (src/eigen_blocking.h),
  // and blocks change summation orders: a plain Eigen product changes its last
  // bits under the sizes other CPUs report (asserted below, so the pin is
  // still needed for the products left to Eigen). The model's weights and its
  // evaluation run on the fixed-order kernels (src/fixed_order_product.h),
  // whose order depends on nothing: tv_paper_size made and evaluated under
  // those sizes gives this machine's bits.
  const std::ptrdiff_t l1 = Eigen::l1CacheSize(), l2 = Eigen::l2CacheSize(), l3 = Eigen::l3CacheSize();
  const auto net = BiLipNet::Load(TestVector("tv_paper_size.safetensors"));
  const PointBatch x = (PointBatch::Random(2, 3000).array() * 0.5 + 0.5).matrix();
  PointBatch y_ref;
  Eigen::MatrixXd J_ref;
  net->EvaluateWithJacobian(x, &y_ref, &J_ref);
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(128, 300), B = Eigen::MatrixXd::Random(300, 128);
  const Eigen::MatrixXd AB_ref = A * B;
  // A 16 KB L1 (older CPUs; Eigen's default when none is reported), and what this VM reports.
  const std::ptrdiff_t reported[2][3] = {{16 * 1024, 256 * 1024, 8 << 20}, {48 * 1024, 1 << 20, 508 << 20}};
  bool eigen_differs = false;
  for (const auto& sizes : reported) {
    PointBatch y_there, y_made_there;
    Eigen::MatrixXd J_there, J_made_there;
    Eigen::setCpuCacheSizes(sizes[0], sizes[1], sizes[2]);
    const Eigen::MatrixXd AB_there = A * B;
    net->EvaluateWithJacobian(x, &y_there, &J_there);
    const auto made_there = BiLipNet::Load(TestVector("tv_paper_size.safetensors"));
    made_there->EvaluateWithJacobian(x, &y_made_there, &J_made_there);
    Eigen::setCpuCacheSizes(l1, l2, l3);
    eigen_differs = eigen_differs || !(AB_there == AB_ref);
    EXPECT_TRUE(y_there == y_ref) << sizes[0];
    EXPECT_TRUE(J_there == J_ref) << sizes[0];
    EXPECT_TRUE(y_made_there == y_ref) << sizes[0];
    EXPECT_TRUE(J_made_there == J_ref) << sizes[0] << ": largest difference "
                                       << (J_made_there - J_ref).cwiseAbs().maxCoeff();
  }
  EXPECT_TRUE(eigen_differs) << "Eigen's blocking no longer follows the cache sizes (is the pin still needed?)";
}

}  // namespace
}  // namespace diffeocert

#include <diffeocert/src/accurate_product.h>

#include <boost/multiprecision/cpp_bin_float.hpp>
#include <boost/multiprecision/eigen.hpp>

namespace diffeocert {
namespace {

TEST(AccurateProductTest, MatchesLongDoubleAndBoundsItsError) {
  // Against an independent long-double product: the bound must hold and be
  // far below plain double rounding.
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(40, 128) * 3.0, B = Eigen::MatrixXd::Random(128, 30);
  const AccurateMatrix P = AccurateProduct(A, B);
  const MatrixX<long double> exact = A.cast<long double>() * B.cast<long double>();
  const MatrixX<long double> got = P.hi.cast<long double>() + P.lo.cast<long double>();
  const double diff = static_cast<double>((exact - got).norm());
  // The long-double reference itself is good to ~128 * 5.4e-20 relative.
  EXPECT_LE(diff, P.err + 128 * 5.5e-20 * static_cast<double>(exact.norm()) * 11);
  EXPECT_LT(P.err, 1e-18 * A.norm() * B.norm());
  const Eigen::MatrixXd plain = A * B;
  EXPECT_LE((P.Rounded() - plain).norm(), 1e-13 * plain.norm());
}

// Factors held as unevaluated sums (Z_hi + Z_lo in the Cayley residuals):
// low parts of 2^-22 (the size of an accurate product's lo) and of u relative,
// on either side or both, against the product in quadruple precision (113
// bits, exact here to ~1e-32 relative).
TEST(AccurateProductTest, LowPartsJoinTheProductWithinItsBound) {
  using Quad = boost::multiprecision::cpp_bin_float_quad;
  const Eigen::MatrixXd A = Eigen::MatrixXd::Random(40, 128) * 3.0, B = Eigen::MatrixXd::Random(128, 30);
  const Eigen::MatrixXd A_lo = Eigen::MatrixXd::Random(40, 128) * 0x1p-22,
                        B_lo = Eigen::MatrixXd::Random(128, 30) * 0x1p-53;
  const Eigen::MatrixXd none;
  for (int sides = 1; sides <= 3; ++sides) {
    const Eigen::MatrixXd& al = sides & 1 ? A_lo : none;
    const Eigen::MatrixXd& bl = sides & 2 ? B_lo : none;
    const AccurateMatrix P = AccurateProduct(A, al, B, bl);
    MatrixX<Quad> a = A.cast<Quad>(), b = B.cast<Quad>();
    if (al.size()) a += al.cast<Quad>();
    if (bl.size()) b += bl.cast<Quad>();
    const MatrixX<Quad> exact = a * b;
    const MatrixX<Quad> got = P.hi.cast<Quad>() + P.lo.cast<Quad>();
    const double diff = static_cast<double>((exact - got).norm());
    EXPECT_LE(diff, P.err) << sides;
    EXPECT_LT(P.err, 1e-18 * A.norm() * B.norm()) << sides;  // plain double: ~1e-14
    // The low parts matter: dropping them is far outside the bound.
    const double without = static_cast<double>((exact - (A * B).cast<Quad>()).norm());
    EXPECT_GT(without, 100 * P.err) << sides;
  }
}

// Magnitudes the error-free split cannot take (below 2^-900, above 2^900):
// the plain product with its standard bound, not an internal error (the
// safetensors fuzzer's model with a Cayley scale of 1e170).
TEST(AccurateProductTest, OutOfSplitRangeFallsBackToABoundedPlainProduct) {
  for (const double scale : {1e-280, 1e280}) {
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(6, 16) * scale, B = Eigen::MatrixXd::Random(16, 5);
    const AccurateMatrix P = AccurateProduct(A, B);
    const MatrixX<long double> exact = A.cast<long double>() * B.cast<long double>();
    const double diff = static_cast<double>((exact - P.Rounded().cast<long double>()).norm());
    EXPECT_LE(diff, P.err + 16 * 5.5e-20 * static_cast<double>(exact.norm()) * 11) << scale;
    EXPECT_LE(P.err, 1e-14 * A.stableNorm() * B.stableNorm() + 1e-299) << scale;
  }
}

}  // namespace
}  // namespace diffeocert
