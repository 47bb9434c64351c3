// Statement S7 of docs/proofs.md (the paper's Thm 2): a goal that moves with
// speed |dx*/dt| <= b is tracked by the natural gradient flow with
//   |x(t) - x*(t)| <= kappa (|e(0)| e^{-lambda t} + b / lambda),   e(0) = x(0) - x*(0),
// for x(0) and x*(t) in X' (which stays forward invariant, Nagumo), where
// kappa = nu / mu bounds the distortion of g (world coordinates). The proof
// runs in z-space: e_z = z - z* obeys de_z/dt = -lambda e_z - dz*/dt with
// |dz*/dt| <= nu b, so |e_z(t)| <= |e_z(0)| e^{-lambda t} + nu b / lambda, and
// |e| <= |e_z| / mu, |e_z(0)| <= nu |e(0)|.
//
// kappa comes from the certified constants when the certificate has them
// (properties.stability.kappa.upper_bound), else from the BiLipNet's structural
// nu/mu (true for every x, proved by construction); for maps with neither it is
// the sampled local ratio, and the entry says "measured".
#pragma once

#include <Eigen/Core>
#include <string>

#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::verify {

struct MovingGoalBound {
  double kappa = 0;              // world coordinates: a model-space ratio times max|scale| / min|scale|
  std::string kappa_source;      // where kappa came from
  bool kappa_certified = false;  // a proved bound (certified constants or structural)
  double goal_speed_bound = 0;   // b, world units per second
  double lambda = 1.0;
  // kappa (e0 e^{-lambda t} + b / lambda).
  double Bound(double e0, double t) const;
  double Floor() const { return kappa * goal_speed_bound / lambda; }
  std::string Statement() const;
};

// kappa of a map in world coordinates from a model-space nu/mu.
double WorldKappa(double model_kappa, const Normalization& normalization);
// Structural kappa (nu/mu rounded up), or 0 when the map has no structural bounds.
double StructuralKappa(const DiffeoMap& map, const Normalization& normalization);

struct TrackingCheck {
  int samples = 0;
  double max_error = 0;  // max |x(t_k) - x*(t_k)|
  double max_ratio = 0;  // max over samples of error / bound (<= 1 when the bound holds)
  double at_time = 0;    // where max_ratio is attained
  double final_error = 0;
  // The same statement in z-space, where it has no constants:
  // |e_z(t)| <= |e_z(0)| e^{-lambda t} + (1 - e^{-lambda t}) max|dz*/dt| / lambda,
  // with max|dz*/dt| measured along the goal path's samples. A check of the integrator.
  double z_max_ratio = 0;
  bool holds() const { return max_ratio <= 1.0; }
};

TrackingCheck CheckTracking(const MovingGoalBound& bound, const MovingGoalTrajectory& m, const DiffeoMap& map,
                            const Normalization& normalization);

struct MovingGoalOptions {
  double goal_speed_bound = 0;  // b (world units per second), > 0
  double lambda = 1.0;
  double path_radius_fraction = 0.5;  // the test path: g^{-1} of the circle |z - c| = fraction * r
  int path_points = 720;
  int samples = 401;                       // time samples of the check
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

struct MovingGoalResult {
  MovingGoalBound bound;
  TrackingCheck sampled;
  std::string test_path;  // what was simulated
  Eigen::Vector2d start_world = Eigen::Vector2d::Zero();
  double t_final = 0;
  double seconds = 0;
};

// The bound with `kappa`, and a sampled check on a built-in goal path inside
// X': the goal runs at speed b along g^{-1}(c + fraction r (cos s, sin s)),
// the start is g^{-1}(c - 0.9 r e_1), for max(5, min(lap, 50)) / lambda seconds.
MovingGoalResult CheckMovingGoal(const DiffeoMap& map, const Normalization& normalization,
                                 const Eigen::Vector2d& center, double radius, double kappa,
                                 const std::string& kappa_source, bool kappa_certified,
                                 const MovingGoalOptions& options);

}  // namespace diffeocert::verify
