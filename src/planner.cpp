#include "src/planner.h"

#include <Eigen/Dense>
#include <cmath>

#include "src/error.h"

namespace diffeocert {

Eigen::Matrix2Xd NaturalGradientField(const DiffeoMap& g, const Eigen::Matrix2Xd& x_model,
                                      const Eigen::Vector2d& z_goal, double lambda) {
  DC_THROW_UNLESS(g.dim() == 2);
  PointBatch y;
  Eigen::MatrixXd J;
  g.EvaluateWithJacobian(x_model, &y, &J);
  Eigen::Matrix2Xd f(2, x_model.cols());
  for (Eigen::Index i = 0; i < x_model.cols(); ++i) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(i).data());
    f.col(i) = lambda * G.partialPivLu().solve(z_goal - y.col(i));
  }
  return f;
}

Trajectory PlanTrajectory(const DiffeoMap& g, const Normalization& n, const Eigen::Vector2d& start_world,
                          const Eigen::Vector2d& goal_world, const PlanOptions& options) {
  DC_THROW_UNLESS(options.samples >= 2 && options.t_final > 0 && options.lambda > 0);
  const Eigen::Vector2d z0 = g.Evaluate(n.ToModel(Eigen::VectorXd(start_world)));
  const Eigen::Vector2d zs = g.Evaluate(n.ToModel(Eigen::VectorXd(goal_world)));
  Trajectory tr;
  const int N = options.samples;
  tr.t = Eigen::VectorXd::LinSpaced(N, 0.0, options.t_final);
  tr.z.resize(2, N);
  for (int k = 0; k < N; ++k) {
    const double e = std::exp(-options.lambda * tr.t(k));
    tr.z.col(k) = z0 * e + zs * (1 - e);
  }
  InverseStats stats;
  const PointBatch x = g.Inverse(tr.z, {}, &stats);
  tr.max_inverse_residual = stats.max_relative_residual;
  tr.x_world = n.ToWorld(x);
  const Eigen::Matrix2Xd f = NaturalGradientField(g, x, zs, options.lambda);
  tr.velocity_world = f.array().colwise() / n.scale.array();
  // S6: the push-forward identity G(x) f(x, x*) = lambda (z* - z).
  PointBatch y;
  Eigen::MatrixXd J;
  g.EvaluateWithJacobian(x, &y, &J);
  for (int k = 0; k < N; ++k) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(k).data());
    tr.max_pushforward_residual = std::max(
        tr.max_pushforward_residual, (G * f.col(k) - options.lambda * (zs - y.col(k))).norm());
  }
  return tr;
}

}  // namespace diffeocert
