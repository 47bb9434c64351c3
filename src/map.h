// The interface every diffeomorphism g: R^n -> R^n implements (BiLipNet,
// the paper's Example 1 shear map), so certificates work for all of them.
//
// Batches are matrices with one point per column (n x N), so that layers are
// single matrix products. Jacobians of a batch are (n*n) x N: column i holds
// G(x_i) column-major, i.e. J(r + n*c, i) = d g_r / d x_c.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>

namespace diffeocert {

using PointBatch = Eigen::MatrixXd;  // n x N, one point per column

struct InverseOptions {
  int splitting_iterations = 2;  // Davis-Yin splitting warm start per layer
  int newton_iterations = 30;    // exact finish on the active relu pattern
  double tolerance = 1e-12;      // stop when |g(x) - z| <= tolerance * max(1, |z|)
  // InverseFrom: Newton steps on g from the given start before a point falls
  // back to the cold inverse above.
  int warm_start_iterations = 6;
};

struct InverseStats {
  int64_t points = 0;
  int64_t splitting_iterations = 0;   // total over layers, per point
  double mean_newton_iterations = 0;  // per point and layer
  int64_t unconverged = 0;            // points whose residual stayed above tolerance
  double max_relative_residual = 0;   // max |g(x) - z| / max(1, |z|)
  double seconds = 0;
  // InverseFrom only: points that needed the cold inverse after the warm start.
  int64_t cold_fallbacks = 0;
};

// g and G at a batch of points: at the start points of a warm-started
// inverse (InverseFrom), the by-product of its first Newton step (a
// trajectory's velocity at the previous sample comes for free), or at the
// points it returns.
struct PointEvaluation {
  PointBatch value;          // g(x), n x N
  Eigen::MatrixXd jacobian;  // G(x), (n*n) x N, column-major per point
};
using StartEvaluation = PointEvaluation;

struct StructuralBounds {
  double mu = 0;  // |g(a) - g(b)| >= mu |a - b| for all a, b
  double nu = 0;  // |g(a) - g(b)| <= nu |a - b|
};

// max over columns of |gx - z| / max(1, |z|): the relative residual of an inverse.
double MaxRelativeResidual(const PointBatch& gx, const PointBatch& z);

class DiffeoMap {
 public:
  virtual ~DiffeoMap() = default;
  virtual int dim() const = 0;
  virtual std::string kind() const = 0;  // "bilipnet", "shear"
  // What the model file records beside its weights (safetensors __metadata__:
  // normalisation, goal, box, sphere world; src/model_metadata.h reads it), so
  // that callers need not ask which map they hold. nullptr: the map has none.
  virtual const std::map<std::string, std::string>* metadata() const { return nullptr; }
  // True if g is continuous piecewise affine (relu BiLipNets).
  virtual bool is_piecewise_affine() const = 0;
  // Global bi-Lipschitz bounds when the construction gives them.
  virtual std::optional<StructuralBounds> structural_bounds() const = 0;

  virtual void Evaluate(const PointBatch& x, PointBatch* y) const = 0;
  virtual void EvaluateWithJacobian(const PointBatch& x, PointBatch* y, Eigen::MatrixXd* jacobian) const = 0;
  // Returns x with g(x) ~ z; stats (optional) reports the cost and residuals.
  virtual PointBatch Inverse(const PointBatch& z, const InverseOptions& options = {},
                             InverseStats* stats = nullptr) const = 0;
  // The inverse warm-started from x_start (one column per column of z), for
  // inputs whose solution is near a known point, e.g. the next time sample of
  // a trajectory: Newton on g from x_start, up to options.warm_start_iterations
  // steps, then the cold Inverse for points that did not converge. Same
  // tolerance and statistics as Inverse (mean_newton_iterations: per point,
  // of the warm Newton); `at_start` (optional) receives g and G at x_start,
  // `at_solution` (optional) g and G at the returned points, the same bits as
  // EvaluateWithJacobian of them. The default ignores the start (maps with an
  // exact inverse).
  virtual PointBatch InverseFrom(const PointBatch& z, const PointBatch& x_start, const InverseOptions& options = {},
                                 InverseStats* stats = nullptr, StartEvaluation* at_start = nullptr,
                                 PointEvaluation* at_solution = nullptr) const;

  // Convenience single-point forms.
  Eigen::VectorXd Evaluate(const Eigen::VectorXd& x) const;
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& x) const;
};

}  // namespace diffeocert
