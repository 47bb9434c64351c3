#include <diffeocert/src/shear_map.h>

#include <chrono>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert {

double ShearMap::H(double x1) { return 2.0 * std::sin(x1) + std::cos(5.0 * x1) - 3.0 * x1; }
double ShearMap::HPrime(double x1) { return 2.0 * std::cos(x1) - 5.0 * std::sin(5.0 * x1) - 3.0; }

void ShearMap::Evaluate(const PointBatch& x, PointBatch* y) const {
  DC_THROW_UNLESS(x.rows() == 2);
  y->resize(2, x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    (*y)(0, i) = x(0, i);
    (*y)(1, i) = Phi(x(0, i)) + x(1, i);
  }
}

void ShearMap::EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* jacobian) const {
  Evaluate(x, y);
  jacobian->resize(4, x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    // Column-major G: (0,0), (1,0), (0,1), (1,1).
    (*jacobian)(0, i) = 1.0;
    (*jacobian)(1, i) = PhiPrime(x(0, i));
    (*jacobian)(2, i) = 0.0;
    (*jacobian)(3, i) = 1.0;
  }
}

PointBatch ShearMap::Inverse(const PointBatch& z, const InverseOptions&, InverseStats* stats) const {
  DC_THROW_UNLESS(z.rows() == 2);
  const auto start = std::chrono::steady_clock::now();
  PointBatch x(2, z.cols());
  for (Eigen::Index i = 0; i < z.cols(); ++i) {
    x(0, i) = z(0, i);
    x(1, i) = z(1, i) - Phi(z(0, i));
  }
  if (stats) {
    *stats = InverseStats{};
    stats->points = z.cols();
    PointBatch gx;
    Evaluate(x, &gx);
    stats->max_relative_residual = MaxRelativeResidual(gx, z);
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return x;
}

}  // namespace diffeocert
