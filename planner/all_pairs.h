// All-pairs planning: every start to every goal (or one start along a moving
// goal, Thm 2), with what each pair's outputs report beside its trajectory:
// samples against the safe set, the geodesic distance inside it, the closed
// loop's deviation from the analytic path and the gradient flow's path (S9).
// The pairs are given as a list of indices, so a shard of the pairs (`plan
// --shard`, api/plan_merge.h) runs exactly the code, and gets exactly the
// bits, of the single run (PairBlockSize, planner/trajectories.h).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/sphere_world_paths.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::planner {

// What every pair shares; the pointers outlive the call.
struct PairProblem {
  const DiffeoMap* map = nullptr;
  Normalization normalization = Normalization::Identity(2);
  PlanOptions options;                          // validated
  IntegrationOptions integration;               // closed loop and moving goal (relative tolerance = absolute)
  Eigen::Matrix2Xd starts, goals;               // world; pair p = i * goals + j (start-major)
  const GoalPath* goal_path = nullptr;          // set: a moving goal from starts.col(0), one pair
  const geometry::SafeSet* safe_set = nullptr;  // set: every sample located, geodesic distances
  // X' = g^{-1}(B(center, radius)): the gradient-flow paths' samples outside it are counted.
  std::optional<Eigen::Vector2d> center;
  std::optional<double> radius;
  // Also integrate the closed loop: xdot = f(x, x*) and its deviation from the
  // analytic path; with a sphere world, the navigation-function feedback
  // (planner/sphere_world_feedback.h, exponent `navigation_exponent`), its
  // final distance to the goal and its samples against the safe set.
  bool closed_loop = false;
  double navigation_exponent = 8.0;
  bool compare_gradient_flow = false;  // also integrate the gradient flow (needs center and radius)
  // > 0 (fixed goals, no gradient flow): every trajectory re-timed at this
  // top speed (LimitSpeed, planner/speed_limit.h) before anything else, and
  // the closed loop (or the sphere world's feedback) integrates the scaled
  // field.
  double speed_limit = 0;
  // set: the z-paths are the sphere world's shortest paths (PlanSphereWorldPairList)
  // instead of straight segments; no moving goal or gradient flow.
  const SphereWorldGraph* sphere_world = nullptr;

  bool moving() const { return goal_path != nullptr; }
  size_t pairs() const { return moving() ? 1 : static_cast<size_t>(starts.cols() * goals.cols()); }
};

// Per-pair results, for the pairs `pairs` (global indices, increasing).
struct PairResults {
  std::vector<Eigen::Index> pairs;
  std::vector<Trajectory> trajectories;
  std::optional<MovingGoalTrajectory> moving_plan;
  std::vector<int64_t> outside;    // samples outside the safe set
  std::vector<int> first_outside;  // first such sample, -1: none
  std::vector<double> geodesic;    // NaN: none (no safe set, goal outside, or skipped)
  std::string geodesic_skipped;    // why no geodesic distances were computed (the map is too large), or empty
  std::vector<double> deviation;   // closed loop: max |x_cl - x|
  std::vector<int64_t> cl_steps;
  std::vector<std::optional<double>> cl_stop;
  std::vector<double> cl_final_distance;  // sphere-world feedback: |x(T) - goal| (world)
  std::vector<int64_t> cl_outside;        // sphere-world feedback: samples outside the safe set (-1: no safe set)
  Eigen::Matrix2Xd cl_path;               // sphere-world feedback of a single pair: its samples (world)
  std::vector<std::vector<Eigen::Vector2d>> gradient_paths;  // compare_gradient_flow
  std::vector<int64_t> gradient_leaves;
  PlanStats stats;

  void Resize(size_t n);
};

// The pairs `pairs` of `problem` (whole blocks of PairBlockSize, increasing),
// in parallel (TBB).
PairResults RunPairs(const PairProblem& problem, const std::vector<Eigen::Index>& pairs);

}  // namespace diffeocert::planner
