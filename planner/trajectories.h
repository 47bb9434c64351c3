// The paper's planner: goal-conditioned flows that are straight lines in
// z = g(x) pulled back through g^{-1} (Thm 1, S8, Thm 2).
//
//   natural gradient flow  xdot = f(x, x*) = lambda G(x)^{-1} (g(x*) - g(x)),
//                          z(t) = z* + (z0 - z*) e^{-lambda t}
//   finite-time flow (S8)  xdot = lambda G(x)^{-1} (z* - z) / |z* - z|,
//                          z(t) = z* + (z0 - z*) max(0, 1 - lambda t / |z0 - z*|),
//                          arrival at T = |z0 - z*| / lambda
//
// Two ways to a trajectory, which must agree (tests/planner/trajectories_test.cpp):
//  - analytic: sample z(t) and invert, each sample's inverse warm-started from
//    the previous sample's solution (a few Newton steps on g), batched over
//    pairs (PlanPairs: every start/goal pair in parallel, TBB);
//  - closed loop: integrate xdot = f(x, x*) with an adaptive Runge-Kutta method
//    with error control (Dormand-Prince 5(4), Boost.Odeint's
//    runge_kutta_dopri5 with dense output), which is what a robot running
//    the controller does. The standard gradient flow -lambda grad V (no closed
//    form; S9) is available here for comparison.
// A moving goal (Thm 2) x*(t) is tracked by integrating zdot = lambda (g(x*(t)) - z)
// in z-space and pulling the samples back (PlanMovingGoal).
//
// All coordinates at this interface are world coordinates; the map works in
// model coordinates x_model = scale .* x_world + offset (Normalization).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert {

enum class Flow {
  kNaturalGradient,  // Thm 1: exponential, closed form
  kFiniteTime,       // S8: unit z-speed lambda, arrival at |z0 - z*| / lambda
  kGradient,         // S9: xdot = -lambda grad_x (1/2)|g(x) - z*|^2 (closed loop only; not safe in general)
};
const char* FlowName(Flow flow);  // "natural-gradient", "finite-time", "gradient"
// Throws Error(kUsage) naming the accepted values.
Flow ParseFlow(const std::string& name);

struct PlanOptions {
  double lambda = 1.0;    // rate (1/s)
  double t_final = 10.0;  // seconds
  int samples = 201;      // time samples, uniform in [0, t_final]
  Flow flow = Flow::kNaturalGradient;
  // Each sample's inverse starts from the previous sample's solution; off: a
  // cold inverse per sample (for comparison and benchmarks).
  bool warm_start = true;
  InverseOptions inverse;  // tolerance, cold-inverse settings, warm-start Newton budget
  // Arrival: the first time after which |x(t) - x*| <= arrival_tolerance (world
  // units) at every later sample; found by bisection between samples.
  double arrival_tolerance = 1e-2;
  int arrival_bisections = 16;
  // Path length and largest speed over the whole path, not only the samples:
  // on a piecewise-affine g the path is a polyline whose corners are found
  // exactly between the samples (see RefinePaths in trajectories.cpp); pieces that
  // cross several regions are bisected in time (batched warm inverses) until
  // each crosses at most one, and every piece of a smooth map until shorter
  // than path_chord_relative times the samples' polyline length; at most
  // path_refinement_rounds rounds.
  double path_chord_relative = 1e-2;
  int path_refinement_rounds = 12;
  // Keep the refined polyline in Trajectory::path_world (for sample checks
  // between the time samples and for figures).
  bool keep_refined_path = false;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

struct Trajectory {
  Eigen::Vector2d start_world = Eigen::Vector2d::Zero(), goal_world = Eigen::Vector2d::Zero();
  Eigen::VectorXd t;
  Eigen::Matrix2Xd x_world;             // x(t_k)
  Eigen::Matrix2Xd z;                   // z(t_k), straight in z-space
  Eigen::Matrix2Xd velocity_world;      // f(x(t_k), x*) in world units per second
  double max_inverse_residual = 0;      // max |g(x(t)) - z(t)| / max(1, |z|)
  double max_pushforward_residual = 0;  // max |G f - zdot| / max(1, |zdot|) (statement S6)
  // Statistics.
  double path_length = 0;  // world units: the refined polyline (see PlanOptions)
  // The refined polyline's length between samples k-1 and k (entry 0 is 0;
  // empty where a planner does not refine): LimitSpeed's clock on the
  // fast part of a path, where the flow runs faster than the limit.
  Eigen::VectorXd step_length;
  int64_t path_points = 0;                    // points of the refined polyline (samples included)
  Eigen::Matrix2Xd path_world;                // the refined polyline, when PlanOptions::keep_refined_path
  double max_speed = 0;                       // world units per second, over the refined polyline
  std::optional<double> arrival_time;         // empty: not within arrival_tolerance by t_final
  double final_error = 0;                     // |x(t_final) - x*|, world units
  double z_distance = 0;                      // |z0 - z*|
  std::optional<double> finite_time_arrival;  // finite-time flow: T = |z0 - z*| / lambda
};

struct PlanStats {
  int64_t trajectories = 0;
  int64_t inverses = 0;           // sample inverses (start samples need none)
  int64_t cold_fallbacks = 0;     // warm-started points that needed the cold inverse
  int64_t newton_iterations = 0;  // warm-start Newton iterations, summed over the points
  double seconds = 0;
  // Counts are sums over the pairs, so the stats of disjoint pair lists add
  // up to those of their union (plan --shard; seconds add up as work).
  void Add(const PlanStats& other);
  double mean_newton_iterations() const;  // per warm-started point (0 without warm starts)
};

// f(x, x*) at model points x (columns) for a model-space goal z* = g(x*),
// in model units per second: the flow's right-hand side. kGradient uses the
// world-coordinate potential, so it needs the normalisation's scale.
Eigen::Matrix2Xd FlowField(const DiffeoMap& g, const Normalization& normalization, Flow flow,
                           const Eigen::Matrix2Xd& x_model, const Eigen::Vector2d& z_goal, double lambda);
// Back-compatible name: the natural gradient flow.
Eigen::Matrix2Xd NaturalGradientField(const DiffeoMap& g, const Eigen::Matrix2Xd& x_model,
                                      const Eigen::Vector2d& z_goal, double lambda);

// The analytic z-path of the flow at time t (natural gradient or finite time).
Eigen::Vector2d FlowZ(Flow flow, const Eigen::Vector2d& z0, const Eigen::Vector2d& z_goal, double lambda, double t);

// Every (start, goal) pair, start-major: pair p = i * goals + j. Parallel over
// blocks of pairs; within a block the time samples are stepped together, each
// step one batched warm-started inverse.
std::vector<Trajectory> PlanPairs(const DiffeoMap& g, const Normalization& normalization,
                                  const Eigen::Matrix2Xd& starts_world, const Eigen::Matrix2Xd& goals_world,
                                  const PlanOptions& options = {}, PlanStats* stats = nullptr);

// The pairs are planned in blocks of PairBlockSize(pairs) consecutive pairs
// (block b: pairs [b K, (b + 1) K)), each block's samples stepped together.
// The rounding of a batched matrix product depends on which columns share it,
// so a pair's trajectory depends (in the last bits) on its block; the blocks
// depend only on the number of pairs, not on threads or shards, so every run
// computes every pair the same way. K(P) is the multiple of 4 at or above
// P / 32, from 4 to 128: about 32 blocks (to split) up to 4096 pairs.
Eigen::Index PairBlockSize(Eigen::Index pairs);

// The pairs `pairs` (indices i * goals + j, as PlanPairs) only, in that
// order: a share of an all-pairs plan (plan --shard). `pairs` must be whole
// blocks (PairBlockSize of starts x goals), increasing; each pair's
// trajectory then equals the one PlanPairs gives, bit for bit.
std::vector<Trajectory> PlanPairList(const DiffeoMap& g, const Normalization& normalization,
                                     const Eigen::Matrix2Xd& starts_world, const Eigen::Matrix2Xd& goals_world,
                                     const std::vector<Eigen::Index>& pairs, const PlanOptions& options = {},
                                     PlanStats* stats = nullptr);
// The time samples of every trajectory: samples points uniform in [0, t_final].
Eigen::VectorXd SampleTimes(const PlanOptions& options);

Trajectory PlanTrajectory(const DiffeoMap& g, const Normalization& normalization, const Eigen::Vector2d& start_world,
                          const Eigen::Vector2d& goal_world, const PlanOptions& options = {});

// ---------------------------------------------------------------------------
// A goal path x*(t): samples (t_i, x_i), t_0 = 0 and strictly increasing,
// linear in between, held at the last sample afterwards.
struct GoalPath {
  Eigen::VectorXd t;
  Eigen::Matrix2Xd x_world;
  std::string source;  // for messages

  // Throws Error(kDataError) "<source>: ..." naming the sample.
  void Validate() const;
  Eigen::Vector2d At(double time) const;
  // max over segments of |x_{i+1} - x_i| / (t_{i+1} - t_i): the path's speed bound b.
  double SpeedBound() const;
};
// CSV rows "t,x,y" (an optional header line). Throws Error(kNoInput) for a
// missing file and Error(kDataError) "<path>: line N: ..." for bad rows.
GoalPath ReadGoalPath(const std::string& path);
GoalPath ParseGoalPath(const std::string& text, const std::string& source);

struct MovingGoalTrajectory {
  Trajectory trajectory;           // x(t), z(t); velocity_world = f(x(t), x*(t))
  Eigen::Matrix2Xd goal_world;     // x*(t_k)
  Eigen::VectorXd tracking_error;  // |x(t_k) - x*(t_k)|, world units
  int64_t integration_steps = 0;
};

// Thm 2: zdot = lambda (g(x*(t)) - z), z(0) = g(x0), integrated with
// Dormand-Prince 5(4) (tolerances from `integration`), then x(t_k) = g^{-1}(z(t_k)).
struct IntegrationOptions {
  double absolute_tolerance = 1e-10;  // per step, model/z units
  double relative_tolerance = 1e-10;
  double initial_step = 1e-3;  // seconds
  int64_t max_steps = 1'000'000;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};
MovingGoalTrajectory PlanMovingGoal(const DiffeoMap& g, const Normalization& normalization,
                                    const Eigen::Vector2d& start_world, const GoalPath& goal,
                                    const PlanOptions& options = {}, const IntegrationOptions& integration = {});

// ---------------------------------------------------------------------------
// Closed loop: xdot = f(x, x*(t)) integrated in model coordinates, observed at
// `times` (increasing, times[0] = 0). For the finite-time flow the
// integration stops where |g(x) - z*| <= stop_distance (the field is
// discontinuous at the goal) and the state stays at the goal afterwards.
struct ClosedLoopTrajectory {
  Eigen::VectorXd t;
  Eigen::Matrix2Xd x_world;
  int64_t steps = 0;  // accepted steps
  int64_t field_evaluations = 0;
  std::optional<double> stop_time;  // finite time: when |g(x) - z*| reached stop_distance
};
struct ClosedLoopOptions {
  Flow flow = Flow::kNaturalGradient;
  double lambda = 1.0;
  IntegrationOptions integration;
  double stop_distance = 1e-8;  // z units, finite-time flow only
  // > 0: the field scaled by min(1, speed_limit / |xdot_world|) (world units
  // per second; planner/speed_limit.h): the robot at its top speed.
  double speed_limit = 0;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};
ClosedLoopTrajectory IntegrateClosedLoop(const DiffeoMap& g, const Normalization& normalization,
                                         const Eigen::Vector2d& start_world, const GoalPath& goal,
                                         const Eigen::VectorXd& times, const ClosedLoopOptions& options = {});
// A constant goal as a path.
GoalPath FixedGoal(const Eigen::Vector2d& goal_world);

}  // namespace diffeocert
