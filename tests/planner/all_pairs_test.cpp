// All-pairs planning (planner/all_pairs.h) on the paper's Example 1 shear map,
// whose trajectories are known in closed form: z(t) = z* + (z0 - z*) e^{-t},
// x(t) = (z1, z2 - phi(z1)). Arrival times and path lengths against that
// closed form sampled densely; the pairs' order; samples outside a box safe
// set counted from the closed form; the geodesic distance inside a convex box
// (the straight line); a shard of the pairs equal to the whole run bit for bit.
#include <diffeocert/planner/all_pairs.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert::planner {
namespace {

Eigen::Vector2d ShearX(const Eigen::Vector2d& z) { return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x())); }
Eigen::Vector2d ShearZ(const Eigen::Vector2d& x) { return Eigen::Vector2d(x.x(), ShearMap::Phi(x.x()) + x.y()); }
// x(t) of the natural gradient flow at lambda 1, in closed form.
Eigen::Vector2d ClosedFormX(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, double t) {
  const Eigen::Vector2d zs = ShearZ(start), zg = ShearZ(goal);
  return ShearX(zg + (zs - zg) * std::exp(-t));
}

// Dense sampling of the closed form on [0, t_final]: the polyline's length
// and the last time |x(t) - x*| exceeds the tolerance.
struct Dense {
  double length = 0, arrival = 0;
};
Dense Sample(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, double t_final, double tolerance) {
  const int n = 400000;
  Dense d;
  Eigen::Vector2d prev = start;
  for (int k = 1; k <= n; ++k) {
    const double t = t_final * k / n;
    const Eigen::Vector2d x = ClosedFormX(start, goal, t);
    d.length += (x - prev).norm();
    if ((x - goal).norm() > tolerance) d.arrival = t;
    prev = x;
  }
  return d;
}

struct ShearProblem {
  ShearMap map;
  PairProblem problem;
  ShearProblem() {
    problem.map = &map;
    problem.starts.resize(2, 2);
    problem.starts << 0.5, -0.3, 0.2, 0.1;  // columns (0.5, 0.2), (-0.3, 0.1)
    problem.goals.resize(2, 3);
    problem.goals << -0.3, 0.4, 0.0, 0.4, -0.2, 0.0;  // (-0.3, 0.4), (0.4, -0.2), (0, 0)
  }
};

std::vector<Eigen::Index> AllPairs(size_t n) {
  std::vector<Eigen::Index> all(n);
  for (size_t p = 0; p < n; ++p) all[p] = static_cast<Eigen::Index>(p);
  return all;
}

TEST(AllPairsTest, ArrivalAndLengthMatchTheShearMapsClosedForm) {
  ShearProblem s;
  const PairResults r = RunPairs(s.problem, AllPairs(s.problem.pairs()));
  ASSERT_EQ(r.trajectories.size(), 6u);
  for (Eigen::Index p = 0; p < 6; ++p) {
    const Trajectory& tr = r.trajectories[static_cast<size_t>(p)];
    // Start-major: pair p = i * goals + j.
    const Eigen::Vector2d start = s.problem.starts.col(p / 3), goal = s.problem.goals.col(p % 3);
    EXPECT_EQ(tr.start_world, start) << p;
    EXPECT_EQ(tr.goal_world, goal) << p;
    // Every sample on the closed-form path.
    for (Eigen::Index k = 0; k < tr.t.size(); ++k)
      ASSERT_LE((tr.x_world.col(k) - ClosedFormX(start, goal, tr.t(k))).norm(), 1e-9) << p << " sample " << k;
    const Dense d = Sample(start, goal, 10.0, 1e-2);
    ASSERT_TRUE(tr.arrival_time.has_value()) << p;
    EXPECT_NEAR(*tr.arrival_time, d.arrival, 1e-4) << p;
    EXPECT_NEAR(tr.path_length, d.length, 1e-4 * d.length) << p;
    EXPECT_NEAR(tr.z_distance, (ShearZ(start) - ShearZ(goal)).norm(), 1e-15) << p;
    EXPECT_NEAR(tr.final_error, (ClosedFormX(start, goal, 10.0) - goal).norm(), 1e-9) << p;
  }
  // No safe set, no geodesic; no closed loop.
  for (size_t p = 0; p < 6; ++p) {
    EXPECT_TRUE(std::isnan(r.geodesic[p]));
    EXPECT_EQ(r.outside[p], 0);
    EXPECT_TRUE(std::isnan(r.deviation[p]));
  }
  EXPECT_EQ(r.stats.trajectories, 6);
}

TEST(AllPairsTest, SamplesOutsideABoxAndTheGeodesicInsideIt) {
  ShearProblem s;
  // The box [-0.35, 0.55] x [-0.25, 0.45] holds every start and goal; the
  // shear pushes some paths out of it.
  const geometry::SafeSet box =
      geometry::SafeSet::ParseWkt("POLYGON ((-0.35 -0.25, 0.55 -0.25, 0.55 0.45, -0.35 0.45, -0.35 -0.25))", "box");
  s.problem.safe_set = &box;
  const PairResults r = RunPairs(s.problem, AllPairs(6));
  int64_t any_outside = 0;
  for (Eigen::Index p = 0; p < 6; ++p) {
    const size_t q = static_cast<size_t>(p);
    const Eigen::Vector2d start = s.problem.starts.col(p / 3), goal = s.problem.goals.col(p % 3);
    int64_t outside = 0;
    int first = -1;
    const Trajectory& tr = r.trajectories[q];
    for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
      const Eigen::Vector2d x = ClosedFormX(start, goal, tr.t(k));
      if (!(x.x() > -0.35 && x.x() < 0.55 && x.y() > -0.25 && x.y() < 0.45)) {
        if (first < 0) first = static_cast<int>(k);
        ++outside;
      }
    }
    EXPECT_EQ(r.outside[q], outside) << p;
    EXPECT_EQ(r.first_outside[q], first) << p;
    any_outside += outside;
    // Convex: the geodesic is the segment.
    EXPECT_NEAR(r.geodesic[q], (start - goal).norm(), 1e-12) << p;
  }
  EXPECT_GT(any_outside, 0);  // the test would not test the count otherwise
}

TEST(AllPairsTest, AShardOfThePairsIsTheWholeRunsBits) {
  ShearProblem s;
  s.problem.closed_loop = true;
  s.problem.center = Eigen::Vector2d::Zero();
  s.problem.radius = 1.0;
  s.problem.compare_gradient_flow = true;
  const PairResults all = RunPairs(s.problem, AllPairs(6));
  // PairBlockSize(6) = 4: blocks {0..3} and {4, 5}.
  ASSERT_EQ(PairBlockSize(6), 4);
  const PairResults second = RunPairs(s.problem, {4, 5});
  for (size_t q = 0; q < 2; ++q) {
    const size_t p = q + 4;
    EXPECT_EQ(second.pairs[q], static_cast<Eigen::Index>(p));
    EXPECT_EQ(second.trajectories[q].x_world, all.trajectories[p].x_world);
    EXPECT_EQ(second.trajectories[q].path_length, all.trajectories[p].path_length);
    EXPECT_EQ(second.deviation[q], all.deviation[p]);
    EXPECT_EQ(second.gradient_leaves[q], all.gradient_leaves[p]);
  }
  // The closed loop follows the analytic path (Dormand-Prince at 1e-10).
  for (size_t p = 0; p < 6; ++p) EXPECT_LT(all.deviation[p], 1e-6) << p;
}

TEST(AllPairsTest, AMovingGoalIsOnePairFromTheFirstStart) {
  ShearProblem s;
  const GoalPath path = ParseGoalPath("t,x,y\n0,-0.3,0.4\n5,0.4,-0.2\n", "path");
  s.problem.goal_path = &path;
  EXPECT_EQ(s.problem.pairs(), 1u);
  const PairResults r = RunPairs(s.problem, {0});
  ASSERT_TRUE(r.moving_plan.has_value());
  EXPECT_EQ(r.trajectories[0].start_world, s.problem.starts.col(0));
  // The goal samples follow the path (linear, then held).
  EXPECT_NEAR((r.moving_plan->goal_world.col(0) - Eigen::Vector2d(-0.3, 0.4)).norm(), 0, 1e-15);
  const Eigen::Index last = r.moving_plan->goal_world.cols() - 1;
  EXPECT_NEAR((r.moving_plan->goal_world.col(last) - Eigen::Vector2d(0.4, -0.2)).norm(), 0, 1e-15);
}

}  // namespace
}  // namespace diffeocert::planner
