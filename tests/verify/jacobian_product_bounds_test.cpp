// Singular-value bounds of a product of 2 x 2 layers known to within errors
// (verify/jacobian_product_bounds.cpp) against Eigen's SVD of products of
// perturbed layers, the perturbations drawn on the error spheres and the
// products taken in long double.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include <diffeocert/verify/jacobian_product_bounds_internal.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify::regions {
namespace {

Eigen::Matrix2d Rotation(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

TEST(JacobianProductBounds, ClosedFormSingularValuesMatchEigensSvd) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> d(-3, 3);
  for (int t = 0; t < 2000; ++t) {
    Eigen::Matrix2d G;
    G << d(rng), d(rng), d(rng), d(rng);
    const Eigen::Vector2d s = G.jacobiSvd().singularValues();
    const auto [smax, smin] = SingularValues2(G);
    EXPECT_NEAR(smax / s(0), 1.0, 1e-14);
    // smin = |det| / smax: relative error about kappa u.
    EXPECT_NEAR(smin, s(1), 1e-14 * s(0));
  }
  // Ill-conditioned with known singular values 4 and 1e-9.
  const Eigen::Matrix2d G = Rotation(0.3) * Eigen::Vector2d(4, 1e-9).asDiagonal() * Rotation(-1.1);
  const auto [smax, smin] = SingularValues2(G);
  EXPECT_NEAR(smax, 4.0, 1e-14);
  EXPECT_NEAR(smin / 1e-9, 1.0, 1e-6);
}

// Random layers with singular values in [0.5, 2], each within eps of the exact one.
struct Layers {
  std::vector<Eigen::Matrix2d> M;
  std::vector<double> eps;
  std::vector<const Eigen::Matrix2d*> pointers() const {
    std::vector<const Eigen::Matrix2d*> p;
    for (const auto& m : M) p.push_back(&m);
    return p;
  }
};

Layers RandomLayers(std::mt19937_64& rng, int depth, double relative_error) {
  std::uniform_real_distribution<double> angle(0, 6.283), sv(0.5, 2);
  Layers L;
  for (int k = 0; k < depth; ++k) {
    L.M.push_back(Rotation(angle(rng)) * Eigen::Vector2d(sv(rng), sv(rng)).asDiagonal() * Rotation(angle(rng)));
    L.eps.push_back(relative_error * L.M.back().norm());
  }
  return L;
}

TEST(JacobianProductBounds, ContainEveryProductOfPerturbedLayers) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    const Layers L = RandomLayers(rng, 2 + trial % 10, trial % 2 ? 1e-6 : 1e-3);
    const ProductBounds precise = BoundProduct(L.pointers(), L.eps);
    const ProductBounds fast = BoundProductFast(L.pointers(), L.eps);
    // The bounds are not trivial: first order in the errors.
    EXPECT_GT(precise.sigma_min_lower, 0.0);
    EXPECT_LE(precise.sigma_max_upper, fast.sigma_max_upper * (1 + 1e-12));
    for (int s = 0; s < 300; ++s) {
      Eigen::Matrix<long double, 2, 2> P = Eigen::Matrix<long double, 2, 2>::Identity();
      for (size_t k = 0; k < L.M.size(); ++k) {
        Eigen::Matrix2d D;
        D << normal(rng), normal(rng), normal(rng), normal(rng);
        D *= L.eps[k] / D.norm() * (s % 3 == 0 ? 1.0 : 0.5);  // on the sphere, or inside it
        P = (L.M[k] + D).cast<long double>() * P;
      }
      const Eigen::Matrix2d Pd = P.cast<double>();
      const Eigen::Vector2d sv = Pd.jacobiSvd().singularValues();
      const double slack = 1e-14 * sv(0);  // Eigen's SVD and the cast
      EXPECT_LE(sv(0), precise.sigma_max_upper + slack);
      EXPECT_GE(sv(1), precise.sigma_min_lower - slack);
      EXPECT_GE(sv(0), precise.sigma_max_lower - slack);
      EXPECT_LE(sv(1), precise.sigma_min_upper + slack);
      EXPECT_LE((Pd - precise.G).jacobiSvd().singularValues()(0), precise.error + slack);
      EXPECT_LE(sv(0), fast.sigma_max_upper + slack);
      EXPECT_GE(sv(1), fast.sigma_min_lower - slack);
      EXPECT_LE((Pd - fast.G).jacobiSvd().singularValues()(0), fast.error + slack);
    }
  }
}

TEST(JacobianProductBounds, ExactLayersGiveTheProductsSingularValues) {
  // eps = 0: only the rounding of the product separates the bounds.
  std::mt19937_64 rng(3);
  const Layers L = RandomLayers(rng, 12, 0);
  const ProductBounds b = BoundProduct(L.pointers(), L.eps);
  Eigen::Matrix<long double, 2, 2> P = Eigen::Matrix<long double, 2, 2>::Identity();
  for (const auto& m : L.M) P = m.cast<long double>() * P;
  const Eigen::Vector2d sv = P.cast<double>().jacobiSvd().singularValues();
  EXPECT_NEAR(b.sigma_max_upper / sv(0), 1.0, 1e-13);
  EXPECT_NEAR(b.sigma_min_lower / sv(1), 1.0, 1e-12);
  EXPECT_LE(b.sigma_min_lower, sv(1) * (1 + 1e-15));
  EXPECT_GE(b.sigma_max_upper, sv(0) * (1 - 1e-15));
}

}  // namespace
}  // namespace diffeocert::verify::regions
