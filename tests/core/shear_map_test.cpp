#include <diffeocert/src/shear_map.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

namespace diffeocert {
namespace {

TEST(ShearMapTest, MatchesThePapersFormula) {
  ShearMap g;
  const double x1 = 0.7, x2 = -0.3;
  const double h = 2 * std::sin(x1) + std::cos(5 * x1) - 3 * x1;
  const Eigen::VectorXd y = g.Evaluate(Eigen::Vector2d(x1, x2));
  EXPECT_DOUBLE_EQ(y(0), x1);
  EXPECT_DOUBLE_EQ(y(1), h * x1 + x2);
}

TEST(ShearMapTest, JacobianMatchesCentralDifferencesAndHasUnitDeterminant) {
  ShearMap g;
  for (double x1 : {-1.3, -0.2, 0.0, 0.4, 1.1}) {
    const Eigen::Vector2d x(x1, 0.25);
    const Eigen::MatrixXd J = g.Jacobian(x);
    const double h = 1e-6;
    for (int c = 0; c < 2; ++c) {
      Eigen::Vector2d e = Eigen::Vector2d::Zero();
      e(c) = h;
      const Eigen::VectorXd fd = (g.Evaluate(Eigen::VectorXd(x + e)) - g.Evaluate(Eigen::VectorXd(x - e))) / (2 * h);
      EXPECT_NEAR((J.col(c) - fd).norm(), 0.0, 1e-8);
    }
    EXPECT_DOUBLE_EQ(J.determinant(), 1.0);
  }
}

}  // namespace
}  // namespace diffeocert
