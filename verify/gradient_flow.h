// Statement S9 of docs/proofs.md (the paper's Example 1 and Fig. 5): the
// natural gradient flow keeps X' = g^{-1}(B(c, r)) forward invariant for every
// goal in X'; the standard gradient flow of the same potential does not.
//
// With V(x) = (lambda/2) |g(x) - z*|^2, z* = g(x*), in world coordinates
// (x_model = D x_world + o, D diagonal):
//   natural gradient flow  xdot = lambda D^{-1} G(x)^{-1} (z* - g(x))
//   gradient flow          xdot = -grad V = -lambda D G(x)^T (g(x) - z*)
// The boundary of X' is {x : |g(x) - c| = r}; its outward normal is
// n(x) = D G^T (g - c) / |D G^T (g - c)|. The outward normal component n . xdot
// decides whether the flow leaves X' at x (Nagumo).
//
// Natural gradient flow: n . xdot = -lambda (r^2 - <z* - c, g(x) - c>) / |D G^T (g(x) - c)|,
// negative for every boundary point and every goal with |z* - c| < r
// (Cauchy-Schwarz): certified by this identity, for the exact flow.
// Gradient flow: with g(x) - c = r u and A = G D^2 G^T, the component is
// lambda r (rho u^T A w - u^T A u) / |D G^T u| for the goal z* = c + rho r w,
// maximised over goals |z* - c| <= rho r in closed form by w = A u / |A u|:
//   F(u) = lambda r (rho |A u| - u^T A u) / |D G^T u|,
// positive wherever u is not an eigenvector of A (and rho is near 1). The
// search maximises F over the boundary angle (dense batched samples, NLopt
// DIRECT-L, then Ipopt) and re-evaluates the best (boundary point, goal) pair
// from scratch: a witness anyone can check with eval/inverse.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::verify {

struct GradientFlowOptions {
  double lambda = 1.0;
  int samples = 1024;            // boundary angles in one batched inverse
  int global_evaluations = 300;  // NLopt DIRECT-L budget over the angle
  int starts = 3;                // Ipopt refinements from the best distinct angles
  // The witness goal lies at |z* - c| = goal_radius_fraction * r, strictly
  // inside X' (its membership is checked with the rounding bounded).
  double goal_radius_fraction = 0.99;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

// Both flows' outward normal components at a model point x for a model goal,
// in world units per second (the components' signs do not depend on units).
double GradientFlowOutward(const DiffeoMap& map, const Normalization& normalization, const Eigen::Vector2d& center,
                           const Eigen::Vector2d& x_model, const Eigen::Vector2d& goal_model, double lambda);
double NaturalGradientOutward(const DiffeoMap& map, const Normalization& normalization, const Eigen::Vector2d& center,
                              const Eigen::Vector2d& x_model, const Eigen::Vector2d& goal_model, double lambda);

struct FlowWitness {
  double angle = 0;  // boundary point x = g^{-1}(c + r (cos angle, sin angle))
  Eigen::Vector2d boundary_world = Eigen::Vector2d::Zero(), boundary_model = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal_world = Eigen::Vector2d::Zero(), goal_model = Eigen::Vector2d::Zero();
  double outward = 0;            // GradientFlowOutward at (boundary, goal), re-evaluated
  double boundary_residual = 0;  // | |g(x) - c| - r |, double evaluation
  double goal_distance = 0;      // |g(x*) - c| (double), < r
  bool goal_in_x_prime = false;  // proved: |g_exact(x*) - c| < r with the rounding bounded
};

struct GradientFlowResult {
  double lambda = 1.0;
  double radius = 0;
  double goal_radius_fraction = 0;  // the goals' ball |z* - c| <= fraction * r of the gradient-flow sup
  // Gradient flow: the largest outward component found (closed-form sup over
  // goals at the witness radius) and its witness when it is positive.
  double gradient_max_outward = 0;
  std::optional<FlowWitness> gradient_witness;
  std::string found_by;  // "sampling", "nlopt-direct-l", "ipopt"
  // Natural gradient flow: the largest outward component over the sampled
  // boundary points with their worst goal (on the same ball): a check of the
  // identity above, always negative.
  double natural_max_outward_sampled = 0;
  Eigen::Vector2d natural_max_at_world = Eigen::Vector2d::Zero();
  int64_t evaluations = 0;                 // points of g^{-1} and G evaluated
  int global_evaluations = 0, starts = 0;  // the DIRECT-L budget and Ipopt starts that ran (options)
  double seconds = 0;
};

// The natural gradient flow's argument, for statements and reports.
const char* NaturalGradientStatement();

class MapEnclosure;

// `enclosure` (optional, of `map`): the proofs' shared enclosure, so that a
// BiLipNet's weight rounding bounds are not computed a second time for the
// witness's membership check.
GradientFlowResult CompareGradientFlows(const DiffeoMap& map, const Normalization& normalization,
                                        const Eigen::Vector2d& center, double radius,
                                        const GradientFlowOptions& options = {},
                                        const MapEnclosure* enclosure = nullptr);

}  // namespace diffeocert::verify
