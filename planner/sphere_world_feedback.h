// A feedback field on the sphere world Z (issue 26, "a feedback field for the
// closed loop"): the navigation function of Rimon and Koditschek (IEEE T-RA
// 1992), pulled back as the paper's natural gradient
//   xdot = -lambda G(x)^{-1} grad phi(g(x)),  so  zdot = -lambda grad phi(z).
//
// In coordinates u = (z - c_0) / R (so the numbers stay O(1) for any R):
//   gamma = |u - u*|^2,  beta_0 = 1 - |u|^2,  beta_i = |u - u_i|^2 - (r_i / R)^2,
//   beta = prod_j beta_j,  phi = gamma / (gamma^k + beta)^(1/k),
//   grad_u phi = (gamma^k + beta)^(-1/k - 1) (beta grad gamma - (gamma / k) grad beta),
// with r_i = rho_i + m the planner's inflated radii (SphereWorldGraph). phi is
// 0 at the goal only, 1 on the boundary of Z_m (beta = 0) and below 1 inside,
// so the gradient flow keeps phi(z(t)) decreasing and never reaches the
// boundary: forward invariance of Z_m. On the boundary -grad phi is
// (gamma / k) S^(-1/k-1) times -grad beta, which points into Z_m (the outward
// component is <= 0, Nagumo). Rimon and Koditschek prove phi a navigation
// function (a Morse function whose only minimum is the goal; its other
// critical points are saddles, whose stable manifolds have measure zero) for
// every k at or above a bound that depends on the world; convergence from
// almost every start needs such a k, which is the tuning (`exponent`).
// What is *proved here* is forward invariance and the sign on the boundary;
// the tuning is checked by the tests (sampled starts converge), not certified.
#pragma once

#include <string>

#include <Eigen/Core>

#include <diffeocert/planner/sphere_world_paths.h>
#include <diffeocert/planner/trajectories.h>

namespace diffeocert {

class NavigationFunction {
 public:
  // Error(kDataError) if the goal is not an admissible end (SphereWorldGraph::Inadmissible);
  // Error(kUsage) if exponent < 1.
  NavigationFunction(const SphereWorldGraph& graph, const Eigen::Vector2d& goal, double exponent);
  double Value(const Eigen::Vector2d& z) const;
  Eigen::Vector2d Gradient(const Eigen::Vector2d& z) const;  // d phi / d z
  // beta(z) > 0: z in the interior of Z_m.
  double Beta(const Eigen::Vector2d& z) const;

 private:
  void Terms(const Eigen::Vector2d& z, double* gamma, double* beta, Eigen::Vector2d* grad_gamma,
             Eigen::Vector2d* grad_beta) const;
  const SphereWorldGraph* graph_;
  Eigen::Vector2d goal_u_;
  double k_;
};

struct FeedbackOptions {
  double lambda = 1.0;    // zdot = -lambda grad phi
  double exponent = 8.0;  // the navigation function's k
  IntegrationOptions integration;
  // > 0: the field scaled by min(1, speed_limit / |xdot_world|) (world units
  // per second): a positive factor, so the same orbits, the same forward
  // invariance of X' and the same decrease of phi along them, at most this fast.
  double speed_limit = 0;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

// xdot = -lambda G(x)^{-1} grad phi(g(x)) in model coordinates, Dormand-Prince
// 5(4) with dense output (Boost.Odeint), observed at `times` (increasing,
// times[0] = 0). Error(kDataError) if the start's or goal's image is not in Z_m.
ClosedLoopTrajectory IntegrateSphereWorldFeedback(const DiffeoMap& g, const Normalization& normalization,
                                                  const SphereWorldGraph& graph, const Eigen::Vector2d& start_world,
                                                  const Eigen::Vector2d& goal_world, const Eigen::VectorXd& times,
                                                  const FeedbackOptions& options = {});

}  // namespace diffeocert
