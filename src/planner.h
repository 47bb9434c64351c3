// The paper's planner: the natural gradient flow xdot = f(x, x*) =
// lambda G(x)^{-1} (g(x*) - g(x)) has the explicit solution
// x(t) = g^{-1}(z(t)), z(t) = z0 e^{-lambda t} + z* (1 - e^{-lambda t}):
// straight lines in z-space pulled back through g^{-1} (batched inverse).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "src/map.h"
#include "src/normalization.h"

namespace diffeocert {

struct PlanOptions {
  double lambda = 1.0;    // rate
  double t_final = 5.0;   // seconds
  int samples = 101;      // time samples in [0, t_final]
};

struct Trajectory {
  Eigen::VectorXd t;
  Eigen::Matrix2Xd x_world;       // x(t)
  Eigen::Matrix2Xd z;             // z(t), a straight segment
  Eigen::Matrix2Xd velocity_world;  // f(x(t), x*) in world units per second
  double max_inverse_residual = 0;      // max |g(x(t)) - z(t)| / max(1, |z|)
  double max_pushforward_residual = 0;  // max |G f - lambda (z* - z)| (statement S6)
};

// f(x, x*) at model points x (columns) for a model-space goal: lambda G^{-1}(z* - g(x)).
Eigen::Matrix2Xd NaturalGradientField(const DiffeoMap& g, const Eigen::Matrix2Xd& x_model,
                                      const Eigen::Vector2d& z_goal, double lambda);

Trajectory PlanTrajectory(const DiffeoMap& g, const Normalization& normalization, const Eigen::Vector2d& start_world,
                          const Eigen::Vector2d& goal_world, const PlanOptions& options = {});

}  // namespace diffeocert
