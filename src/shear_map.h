// The paper's Example 1: g(x) = (x1, h(x1) x1 + x2) with
// h(x1) = 2 sin x1 + cos 5 x1 - 3 x1, a diffeomorphism with the exact inverse
// x1 = z1, x2 = z2 - h(z1) z1. Smooth, not piecewise affine; det G = 1.
#pragma once

#include <diffeocert/src/map.h>

namespace diffeocert {

class ShearMap final : public DiffeoMap {
 public:
  static double H(double x1);
  static double HPrime(double x1);
  // phi(x1) = h(x1) x1, the shear term, and its derivatives.
  static double Phi(double x1) { return H(x1) * x1; }
  static double PhiPrime(double x1) { return HPrime(x1) * x1 + H(x1); }

  int dim() const override { return 2; }
  std::string kind() const override { return "shear"; }
  bool is_piecewise_affine() const override { return false; }
  // Not globally bi-Lipschitz on R^2 (phi grows like 3 x1^2): no structural bounds.
  std::optional<StructuralBounds> structural_bounds() const override { return std::nullopt; }

  void Evaluate(const PointBatch& x, PointBatch* y) const override;
  void EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* jacobian) const override;
  PointBatch Inverse(const PointBatch& z, const InverseOptions& options = {},
                     InverseStats* stats = nullptr) const override;
  using DiffeoMap::Evaluate;
};

}  // namespace diffeocert
