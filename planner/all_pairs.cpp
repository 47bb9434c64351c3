#include <diffeocert/planner/all_pairs.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/planner/sphere_world_feedback.h>
#include <diffeocert/src/error.h>

namespace diffeocert::planner {
namespace {

// Samples (columns of `x`) not inside `set`, and the first one's index (-1: none).
int64_t CountOutside(const geometry::SafeSet& set, const Eigen::Matrix2Xd& x, int* first) {
  int64_t outside = 0;
  *first = -1;
  for (Eigen::Index k = 0; k < x.cols(); ++k)
    if (set.Locate(x.col(k)) != geometry::Location::kInside) {
      if (*first < 0) *first = static_cast<int>(k);
      ++outside;
    }
  return outside;
}

}  // namespace

void PairResults::Resize(size_t n) {
  pairs.resize(n);
  trajectories.resize(n);
  outside.assign(n, 0);
  first_outside.assign(n, -1);
  geodesic.assign(n, NAN);
  deviation.assign(n, NAN);
  cl_steps.assign(n, 0);
  cl_stop.assign(n, std::nullopt);
  cl_final_distance.assign(n, NAN);
  cl_outside.assign(n, -1);
  gradient_paths.assign(n, {});
  gradient_leaves.assign(n, 0);
}

PairResults RunPairs(const PairProblem& problem, const std::vector<Eigen::Index>& pair_list) {
  const DiffeoMap* map = problem.map;
  const Normalization& n = problem.normalization;
  const PlanOptions& opt = problem.options;
  const bool moving = problem.moving();
  const geometry::SafeSet* set = problem.safe_set;
  IntegrationOptions integration = problem.integration;
  integration.relative_tolerance = integration.absolute_tolerance;
  PairResults out;
  const size_t P = pair_list.size();
  out.Resize(P);
  out.pairs = pair_list;
  std::vector<Trajectory>& trajectories = out.trajectories;
  if (moving) {
    if (P > 0) {
      const auto t0 = std::chrono::steady_clock::now();
      out.moving_plan = PlanMovingGoal(*map, n, problem.starts.col(0), *problem.goal_path, opt, integration);
      trajectories[0] = out.moving_plan->trajectory;
      out.stats.trajectories = 1;
      out.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
  } else if (problem.sphere_world) {
    trajectories = PlanSphereWorldPairList(*map, n, *problem.sphere_world, problem.starts, problem.goals, pair_list,
                                           opt, &out.stats);
  } else {
    trajectories = PlanPairList(*map, n, problem.starts, problem.goals, pair_list, opt, &out.stats);
  }
  const Eigen::Index G = moving ? 1 : problem.goals.cols();
  if (problem.speed_limit > 0) {
    DC_THROW_UNLESS(!moving && !problem.compare_gradient_flow);
    tbb::parallel_for(size_t{0}, P, [&](size_t p) { LimitSpeed(problem.speed_limit, &trajectories[p]); });
  }

  // ---- samples against the safe set; geodesic distances -----------
  if (set) {
    tbb::parallel_for(size_t{0}, P, [&](size_t p) {
      out.outside[p] = CountOutside(*set, trajectories[p].x_world, &out.first_outside[p]);
    });
    if (!moving && P > 0 && !geometry::VisibilityGraph::Fits(*set, &out.geodesic_skipped)) {
      // The samples above are what makes a plan safe; geodesics only rate the paths.
    } else if (!moving && P > 0) {
      // One distance field per goal the pairs reach (each goal's pairs in a row).
      std::vector<std::vector<size_t>> by_goal(static_cast<size_t>(G));
      for (size_t q = 0; q < P; ++q) by_goal[static_cast<size_t>(pair_list[q] % G)].push_back(q);
      const auto graph = std::make_shared<const geometry::VisibilityGraph>(*set);
      tbb::parallel_for(Eigen::Index{0}, G, [&](Eigen::Index j) {
        const auto& mine = by_goal[static_cast<size_t>(j)];
        if (mine.empty() || set->Locate(problem.goals.col(j)) == geometry::Location::kOutside) return;
        const geometry::GeodesicDistance d(graph, problem.goals.col(j));
        for (size_t q : mine) out.geodesic[q] = d(problem.starts.col(pair_list[q] / G));
      });
    }
  }

  // ---- closed loop -----------------------------------------------
  if (problem.closed_loop && problem.sphere_world) {
    // The navigation-function feedback has no analytic path to deviate from:
    // what it is judged by is arrival and safety of its own samples.
    FeedbackOptions fo;
    fo.lambda = opt.lambda;
    fo.exponent = problem.navigation_exponent;
    fo.integration = integration;
    fo.speed_limit = problem.speed_limit;  // observed at the plan's re-timed samples
    ThrowUnlessValid(fo);
    tbb::parallel_for(size_t{0}, P, [&](size_t p) {
      const Trajectory& tr = trajectories[p];
      const ClosedLoopTrajectory cl =
          IntegrateSphereWorldFeedback(*map, n, *problem.sphere_world, tr.start_world, tr.goal_world, tr.t, fo);
      out.cl_final_distance[p] = (cl.x_world.col(cl.x_world.cols() - 1) - tr.goal_world).norm();
      if (P == 1) out.cl_path = cl.x_world;
      out.cl_steps[p] = cl.steps;
      int first = -1;
      if (set) out.cl_outside[p] = CountOutside(*set, cl.x_world, &first);
    });
  } else if (problem.closed_loop) {
    ClosedLoopOptions co;
    co.flow = opt.flow;
    co.lambda = opt.lambda;
    co.integration = integration;
    co.speed_limit = problem.speed_limit;  // observed at the re-timed samples
    tbb::parallel_for(size_t{0}, P, [&](size_t p) {
      const Trajectory& tr = trajectories[p];
      const GoalPath goal = moving ? *problem.goal_path : FixedGoal(tr.goal_world);
      const ClosedLoopTrajectory cl = IntegrateClosedLoop(*map, n, tr.start_world, goal, tr.t, co);
      double dev = 0;
      for (Eigen::Index k = 0; k < tr.t.size(); ++k)
        dev = std::max(dev, (cl.x_world.col(k) - tr.x_world.col(k)).norm());
      out.deviation[p] = dev;
      out.cl_steps[p] = cl.steps;
      out.cl_stop[p] = cl.stop_time;
    });
  }

  // ---- gradient flow paths (S9) ----------------------------------
  if (problem.compare_gradient_flow) {
    ClosedLoopOptions co;
    co.flow = Flow::kGradient;
    co.lambda = opt.lambda;
    co.integration = integration;
    tbb::parallel_for(size_t{0}, P, [&](size_t p) {
      const Trajectory& tr = trajectories[p];
      const ClosedLoopTrajectory cl = IntegrateClosedLoop(*map, n, tr.start_world, FixedGoal(tr.goal_world), tr.t, co);
      PointBatch z;
      map->Evaluate(n.ToModel(Eigen::MatrixXd(cl.x_world)), &z);
      for (Eigen::Index k = 0; k < cl.x_world.cols(); ++k) {
        out.gradient_paths[p].push_back(cl.x_world.col(k));
        out.gradient_leaves[p] += (z.col(k) - *problem.center).norm() > *problem.radius;
      }
    });
  }
  return out;
}

}  // namespace diffeocert::planner
