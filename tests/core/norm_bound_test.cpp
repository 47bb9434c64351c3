// FrobeniusNormUpper and its column forms against norms summed in long double
// (64-bit mantissa; for these sizes its own error is below 1e-17 relative):
// never below, at most ~2 N u above (N entries), at scales near both ends of double's range,
// and a demonstration that the pattern it replaced, norm() * (1 + 1e-15), is not
// an upper bound for blocks of the size of a BiLipNet's weights.
#include <diffeocert/src/norm_bound.h>

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace diffeocert {
namespace {

long double ExactNorm(const Eigen::MatrixXd& m, long double scale = 1) {
  long double s = 0;
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    const long double x = static_cast<long double>(m.data()[i]) / scale;
    s += x * x;
  }
  return std::sqrt(s) * scale;
}

// How far above the exact norm the bound may be: the computed sum up to gamma_N
// above, the bound's 2 gamma_N on top, halved by the square root, and a few roundings.
long double Slack(Eigen::Index n) { return (2 * static_cast<long double>(n) + 16) * 0x1p-53L; }

// Vectors of 256 to 131,072 entries near 1: equal entries (every addition
// rounds the same way) and random ones.
std::vector<Eigen::VectorXd> NearOne() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(0.9, 1.1);
  std::vector<Eigen::VectorXd> out;
  for (int trial = 0; trial < 400; ++trial) {
    Eigen::VectorXd v(1 << (8 + trial % 10));
    const double base = 1.0 + (trial % 7) * 0x1p-27;
    for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = trial % 2 ? d(rng) : base;
    out.push_back(v);
  }
  return out;
}

TEST(NormBoundTest, NeverBelowTheExactNormAndTight) {
  int naive_below = 0;
  for (const Eigen::VectorXd& v : NearOne()) {
    const long double exact = ExactNorm(v);
    const double bound = FrobeniusNormUpper(v);
    EXPECT_GE(static_cast<long double>(bound), exact) << v.size();
    EXPECT_LE(static_cast<long double>(bound), exact * (1 + Slack(v.size()))) << v.size();
    if (static_cast<long double>(v.norm() * (1 + 1e-15)) < exact) ++naive_below;
  }
  // The old pattern fell below the exact norm here (65 of 2,000 such vectors
  // when this test was written; 3e-15 relative at worst).
  EXPECT_GT(naive_below, 0);
}

TEST(NormBoundTest, ScalesNearOverflowAndUnderflow) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> d(-1, 1);
  for (const double scale : {1e-300, 1e-200, 1e-160, 1e160, 1e300}) {
    Eigen::MatrixXd m(64, 48);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = d(rng) * scale;
    const long double exact = ExactNorm(m, scale);
    const double bound = FrobeniusNormUpper(m);
    ASSERT_TRUE(std::isfinite(bound)) << scale;
    EXPECT_GE(static_cast<long double>(bound), exact) << scale;
    EXPECT_LE(static_cast<long double>(bound), exact * (1 + Slack(m.size()))) << scale;
  }
  // Subnormal entries: a true bound, whatever the floor.
  const Eigen::Vector3d tiny(4e-320, -3e-320, 1e-323);
  EXPECT_GE(static_cast<long double>(FrobeniusNormUpper(tiny)), ExactNorm(tiny, 1e-320L));
}

TEST(NormBoundTest, ZeroEmptyAndNonFinite) {
  EXPECT_EQ(FrobeniusNormUpper(Eigen::MatrixXd::Zero(5, 5)), 0.0);
  EXPECT_EQ(FrobeniusNormUpper(Eigen::MatrixXd(0, 3)), 0.0);
  Eigen::Vector2d v(1, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(FrobeniusNormUpper(v), std::numeric_limits<double>::infinity());
  v(1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(FrobeniusNormUpper(v), std::numeric_limits<double>::infinity());
}

TEST(NormBoundTest, ColumnsAndStackedColumns) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> d(0.9, 1.1);
  Eigen::MatrixXd a(4096, 6), b(2048, 6);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = d(rng);
  for (Eigen::Index i = 0; i < b.size(); ++i) b.data()[i] = d(rng);
  a(0, 5) = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd cols = ColumnNormsUpper(a), stacked = StackedColumnNormsUpper(a, b);
  for (Eigen::Index k = 0; k < 5; ++k) {
    const long double ea = ExactNorm(a.col(k)), eb = ExactNorm(b.col(k));
    EXPECT_GE(static_cast<long double>(cols(k)), ea);
    EXPECT_LE(static_cast<long double>(cols(k)), ea * (1 + Slack(a.rows())));
    const long double es = std::sqrt(ea * ea + eb * eb);
    EXPECT_GE(static_cast<long double>(stacked(k)), es);
    EXPECT_LE(static_cast<long double>(stacked(k)), es * (1 + Slack(a.rows() + b.rows())));
  }
  EXPECT_EQ(cols(5), std::numeric_limits<double>::infinity());
  EXPECT_EQ(stacked(5), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace diffeocert
