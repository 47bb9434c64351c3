// Shortest paths in a sphere world (planner/sphere_world_paths.h) against
// independent sources: the closed form around one disk (two tangents and an
// arc), a dense-grid shortest path among several disks (any grid path is a
// feasible path, so it bounds the geodesic from above), dense sampling of every
// path against the disks and the ball, the reversed pair, refusals with their
// messages, and the pull-back through the shear map's closed-form inverse and
// a BiLipNet test vector (g(x(t)) = z(t)).
#include <diffeocert/planner/sphere_world_paths.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numeric>
#include <queue>
#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert {
namespace {

SphereWorldSet MakeSet(const Eigen::Vector2d& c0, double R,
                       const std::vector<std::pair<Eigen::Vector2d, double>>& disks) {
  SphereWorldSet s;
  s.ball_center = c0;
  s.ball_radius = R;
  for (const auto& [c, r] : disks) {
    SphereWorldDisk d;
    d.center = c;
    d.radius = r;
    s.world.disks.push_back(d);
  }
  return s;
}

SphereWorldPathOptions Margin(double m) {
  SphereWorldPathOptions o;
  o.margin = m;
  return o;
}

// Dense sampling of a path: every point at distance >= rho_i + m from each
// disk (up to 1e-12), strictly inside the ball, consecutive samples no
// farther apart than the arc-length step (no jumps), the chord sum equal to
// the stated length, the ends at start and goal.
void ExpectPathInZ(const SphereWorldSet& set, double margin, const ZPath& path, int samples = 20000) {
  const Eigen::VectorXd s = Eigen::VectorXd::LinSpaced(samples, 0.0, path.length);
  const Eigen::Matrix2Xd z = path.Sample(s);
  const double step = path.length / (samples - 1);
  double chords = 0, worst_clearance = 1e300;
  for (Eigen::Index k = 0; k < z.cols(); ++k) {
    ASSERT_LT((z.col(k) - set.ball_center).norm(), set.ball_radius) << "sample " << k;
    for (const SphereWorldDisk& d : set.world.disks)
      worst_clearance = std::min(worst_clearance, (z.col(k) - d.center).norm() - (d.radius + margin));
    if (k > 0) {
      const double c = (z.col(k) - z.col(k - 1)).norm();
      ASSERT_LE(c, step * (1 + 1e-9) + 1e-12) << "jump at sample " << k;
      chords += c;
    }
  }
  EXPECT_GE(worst_clearance, -1e-12);
  EXPECT_NEAR(chords, path.length, 1e-6 * std::max(1.0, path.length));
  EXPECT_LE((z.col(0) - path.start).norm(), 1e-12);
  EXPECT_LE((z.col(z.cols() - 1) - path.goal).norm(), 1e-12);
  // The pieces join up.
  for (size_t i = 0; i + 1 < path.pieces.size(); ++i)
    EXPECT_LE((path.pieces[i].to - path.pieces[i + 1].from).norm(), 1e-12);
}

// Closed form around one disk of radius r at the origin: when the segment pq
// crosses the disk, the shortest path is the tangent from p, the arc, the
// tangent to q: sqrt(|p|^2 - r^2) + sqrt(|q|^2 - r^2) + r (theta - acos(r/|p|) - acos(r/|q|)),
// theta the angle between p and q.
TEST(SphereWorldPaths, AroundOneDiskMatchesTheClosedForm) {
  const double rho = 0.7, m = 1e-3, r = rho + m;
  const SphereWorldSet set = MakeSet(Eigen::Vector2d::Zero(), 5.0, {{Eigen::Vector2d::Zero(), rho}});
  const SphereWorldGraph graph(set, Margin(m));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> radius(0.8, 4.5), angle(0, 2 * M_PI);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const double a = radius(rng), b = radius(rng), ta = angle(rng), tb = angle(rng);
    const Eigen::Vector2d p = a * Eigen::Vector2d(std::cos(ta), std::sin(ta));
    const Eigen::Vector2d q = b * Eigen::Vector2d(std::cos(tb), std::sin(tb));
    const double theta = std::acos(std::clamp(p.dot(q) / (a * b), -1.0, 1.0));
    const double wrap = theta - std::acos(r / a) - std::acos(r / b);
    const ZPath path = graph.ShortestPath(p, q);
    if (wrap <= 0) {
      // The segment misses the disk: the straight line.
      EXPECT_NEAR(path.length, (p - q).norm(), 1e-12);
      continue;
    }
    const double expected = std::sqrt(a * a - r * r) + std::sqrt(b * b - r * r) + r * wrap;
    EXPECT_NEAR(path.length, expected, 1e-11 * expected) << "p " << p.transpose() << " q " << q.transpose();
    ASSERT_EQ(path.pieces.size(), 3u);
    EXPECT_FALSE(path.pieces[0].arc);
    EXPECT_TRUE(path.pieces[1].arc);
    EXPECT_NEAR(path.pieces[1].length, r * wrap, 1e-11);
    EXPECT_FALSE(path.pieces[2].arc);
    ExpectPathInZ(set, m, path, 2000);
    ++checked;
  }
  EXPECT_GT(checked, 50);
  // The symmetric textbook case: (-a, 0) to (a, 0), 2 sqrt(a^2 - r^2) + r (pi - 2 acos(r / a)).
  const double a = 2;
  EXPECT_NEAR(graph.ShortestPath(Eigen::Vector2d(-a, 0), Eigen::Vector2d(a, 0)).length,
              2 * std::sqrt(a * a - r * r) + r * (M_PI - 2 * std::acos(r / a)), 1e-12);
}

// The shortest path on a fine grid (offsets up to 5 cells, every edge checked
// against the inflated disks; the ball is convex and the nodes inside it):
// a feasible path, so at least the geodesic, and within the grid's angular and
// spatial error of it.
std::vector<double> GridDistances(const SphereWorldSet& set, double margin, double h, const Eigen::Vector2d& goal,
                                  int* side_out, Eigen::Vector2d* origin_out) {
  const double R = set.ball_radius;
  const int side = static_cast<int>(std::ceil(2 * R / h)) + 1;
  const Eigen::Vector2d origin = goal - h * Eigen::Vector2d(std::floor((goal.x() - set.ball_center.x() + R) / h),
                                                            std::floor((goal.y() - set.ball_center.y() + R) / h));
  *side_out = side;
  *origin_out = origin;
  auto at = [&](int i, int j) { return Eigen::Vector2d(origin + h * Eigen::Vector2d(i, j)); };
  auto free_point = [&](const Eigen::Vector2d& p) {
    if ((p - set.ball_center).norm() >= R) return false;
    for (const auto& d : set.world.disks)
      if ((p - d.center).norm() < d.radius + margin) return false;
    return true;
  };
  auto free_segment = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    for (const auto& d : set.world.disks) {
      const double u = std::clamp((d.center - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      if ((a + u * ab - d.center).norm() < d.radius + margin) return false;
    }
    return true;
  };
  std::vector<std::pair<int, int>> offsets;
  for (int dx = -5; dx <= 5; ++dx)
    for (int dy = -5; dy <= 5; ++dy)
      if ((dx || dy) && std::gcd(std::abs(dx), std::abs(dy)) == 1) offsets.push_back({dx, dy});
  std::vector<double> dist(static_cast<size_t>(side) * side, 1e300);
  std::vector<char> ok(dist.size());
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) ok[static_cast<size_t>(i) * side + j] = free_point(at(i, j));
  const int gi = static_cast<int>(std::lround((goal - origin).x() / h)),
            gj = static_cast<int>(std::lround((goal - origin).y() / h));
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist[static_cast<size_t>(gi) * side + gj] = 0;
  queue.push({0, gi * side + gj});
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > dist[static_cast<size_t>(u)]) continue;
    const int ui = u / side, uj = u % side;
    for (const auto& [dx, dy] : offsets) {
      const int vi = ui + dx, vj = uj + dy;
      if (vi < 0 || vj < 0 || vi >= side || vj >= side) continue;
      const int v = vi * side + vj;
      if (!ok[static_cast<size_t>(v)]) continue;
      const double nd = d + h * std::hypot(dx, dy);
      if (nd < dist[static_cast<size_t>(v)] && free_segment(at(ui, uj), at(vi, vj))) {
        dist[static_cast<size_t>(v)] = nd;
        queue.push({nd, v});
      }
    }
  }
  return dist;
}

SphereWorldSet FourDisks() {
  return MakeSet(Eigen::Vector2d(0.5, -0.25), 3.0,
                 {{Eigen::Vector2d(0.0, 0.0), 0.6},
                  {Eigen::Vector2d(1.4, 0.3), 0.45},
                  {Eigen::Vector2d(-0.9, -1.3), 0.5},
                  {Eigen::Vector2d(0.7, -1.4), 0.3}});
}

TEST(SphereWorldPaths, SeveralDisksAgainstADenseGridShortestPath) {
  const SphereWorldSet set = FourDisks();
  const double m = 1e-3, h = 0.01;
  const SphereWorldGraph graph(set, Margin(m));
  EXPECT_GT(graph.static_edges(), 0);
  // Ends on grid nodes (the grid is anchored at the goal).
  const Eigen::Vector2d goal(2.3, 0.4);
  int side;
  Eigen::Vector2d origin;
  const std::vector<double> grid = GridDistances(set, m, h, goal, &side, &origin);
  const SphereWorldGraph::GoalTree tree = graph.TreeTo(goal);
  int compared = 0;
  for (const Eigen::Vector2d& start :
       {Eigen::Vector2d(-1.6, 0.6), Eigen::Vector2d(-1.2, -2.0), Eigen::Vector2d(0.2, 1.1), Eigen::Vector2d(0.0, -1.0),
        Eigen::Vector2d(-0.4, 0.9), Eigen::Vector2d(1.2, -2.3)}) {
    const int i = static_cast<int>(std::lround((start - origin).x() / h)),
              j = static_cast<int>(std::lround((start - origin).y() / h));
    const Eigen::Vector2d node = origin + h * Eigen::Vector2d(i, j);
    const double on_grid = grid[static_cast<size_t>(i) * side + j];
    ASSERT_LT(on_grid, 1e300) << "start " << node.transpose() << " not reached on the grid";
    const ZPath path = tree.PathFrom(node);
    // A grid path is feasible: the geodesic is no longer.
    EXPECT_LE(path.length, on_grid * (1 + 1e-12)) << node.transpose();
    // ... and the grid comes within its resolution (directions 11 degrees apart: 0.5%).
    EXPECT_LE(on_grid, 1.006 * path.length + 4 * h) << node.transpose();
    ExpectPathInZ(set, m, path);
    ++compared;
  }
  EXPECT_EQ(compared, 6);
}

TEST(SphereWorldPaths, AllPairsAreSymmetricAndStayInZ) {
  const SphereWorldSet set = FourDisks();
  const double m = 1e-4;
  const SphereWorldGraph graph(set, Margin(m));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector2d> points;
  while (points.size() < 24) {
    const Eigen::Vector2d p = set.ball_center + 3.0 * Eigen::Vector2d(u(rng), u(rng));
    if (graph.Inadmissible(p).empty()) points.push_back(p);
  }
  std::vector<SphereWorldGraph::GoalTree> trees;
  for (const auto& p : points) trees.push_back(graph.TreeTo(p));
  for (size_t a = 0; a < points.size(); ++a)
    for (size_t b = 0; b < points.size(); ++b) {
      const ZPath ab = trees[b].PathFrom(points[a]);
      const double ba = trees[a].DistanceFrom(points[b]);
      EXPECT_NEAR(ab.length, ba, 1e-12 * std::max(1.0, ba)) << a << " -> " << b;
      EXPECT_GE(ab.length, (points[a] - points[b]).norm() * (1 - 1e-15));
      if (a < 3) ExpectPathInZ(set, m, ab, 4000);
    }
}

TEST(SphereWorldPaths, ThroughANarrowGapBetweenDisks) {
  // Two disks 2 m + 1e-6 apart on each side of the segment: the path goes through the gap.
  const double m = 1e-3, gap = 2 * m + 1e-6;
  const SphereWorldSet set = MakeSet(Eigen::Vector2d::Zero(), 4.0,
                                     {{Eigen::Vector2d(0, 1 + gap / 2), 1.0}, {Eigen::Vector2d(0, -1 - gap / 2), 1.0}});
  const SphereWorldGraph graph(set, Margin(m));
  const ZPath path = graph.ShortestPath(Eigen::Vector2d(-2, 0), Eigen::Vector2d(2, 0));
  EXPECT_NEAR(path.length, 4.0, 1e-12);
  ExpectPathInZ(set, m, path);
  // A start off the axis: tangent to the upper disk, through the gap.
  ExpectPathInZ(set, m, graph.ShortestPath(Eigen::Vector2d(-1.5, 1.5), Eigen::Vector2d(1.5, -1.5)));
}

template <typename F>
void ExpectError(F&& f, ExitCode code, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one containing \"" << needle << "\"";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), code) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SphereWorldPaths, EndsOutsideZAndBadWorldsAreRefused) {
  const SphereWorldSet set = FourDisks();
  const double m = 1e-3;
  const SphereWorldGraph graph(set, Margin(m));
  const Eigen::Vector2d fine(2.3, 0.4);
  ExpectError([&] { graph.ShortestPath(Eigen::Vector2d(1.4, 0.5), fine); }, ExitCode::kDataError,
              "start z = (1.4, 0.5): inside disk 1 with its clearance margin");
  ExpectError(
      [&] { graph.ShortestPath(fine, Eigen::Vector2d(0, 0.6005)); }, ExitCode::kDataError,
      "goal z = (0, 0.6005): inside disk 0 with its clearance margin (|z - c_0| = 0.6005 < rho_0 + margin = 0.601)");
  ExpectError([&] { graph.ShortestPath(Eigen::Vector2d(3.6, -0.25), fine); }, ExitCode::kDataError, "outside the ball");
  ExpectError([&] { graph.ShortestPath(Eigen::Vector2d(NAN, 0), fine); }, ExitCode::kDataError, "not finite");
  // A ring of disks around a point with gaps under 2 m would cut it off: refused as overlapping.
  std::vector<std::pair<Eigen::Vector2d, double>> ring;
  const double spacing = 2 * std::sin(M_PI / 6);  // centres on the unit circle, 6 of them, 1 apart
  for (int k = 0; k < 6; ++k)
    ring.push_back({Eigen::Vector2d(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3)), spacing / 2 - 0.5 * m});
  ExpectError([&] { SphereWorldGraph(MakeSet(Eigen::Vector2d::Zero(), 3, ring), Margin(m)); }, ExitCode::kDataError,
              "overlap with the clearance margin");
  // With room for the margin the inside is reachable, through a gap.
  for (auto& d : ring) d.second = spacing / 2 - 1.5 * m;
  const SphereWorldSet open_ring = MakeSet(Eigen::Vector2d::Zero(), 3, ring);
  const SphereWorldGraph ring_graph(open_ring, Margin(m));
  const ZPath out = ring_graph.ShortestPath(Eigen::Vector2d::Zero(), Eigen::Vector2d(2.5, 0.1));
  ExpectPathInZ(open_ring, m, out);
  EXPECT_GT(out.length, 2.5);
  ExpectError(
      [&] {
        SphereWorldGraph(MakeSet(Eigen::Vector2d::Zero(), 1, {{Eigen::Vector2d(0.5, 0), 0.5}}), Margin(m));
      },
      ExitCode::kDataError,
      "disk 0 (centre (0.5, 0), radius 0.5) with the clearance margin 0.001 is not inside the ball");
  ExpectError(
      [&] {
        SphereWorldGraph(MakeSet(Eigen::Vector2d::Zero(), 1, {{Eigen::Vector2d(0, 0), -0.1}}));
      },
      ExitCode::kDataError, "the radius > 0");
  ExpectError([&] { SphereWorldGraph(MakeSet(Eigen::Vector2d::Zero(), 0, {})); }, ExitCode::kDataError,
              "positive radius");
}

TEST(SphereWorldPaths, NoDisksIsTheStraightLine) {
  const SphereWorldSet set = MakeSet(Eigen::Vector2d(1, 1), 2, {});
  const SphereWorldGraph graph(set);
  const ZPath p = graph.ShortestPath(Eigen::Vector2d(0.5, 1), Eigen::Vector2d(2, 1.5));
  ASSERT_EQ(p.pieces.size(), 1u);
  EXPECT_DOUBLE_EQ(p.length, std::hypot(1.5, 0.5));
  EXPECT_EQ(graph.ShortestPath(Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)).length, 0);
}

TEST(SphereWorldPaths, TimeLaws) {
  EXPECT_DOUBLE_EQ(PathArcLength(PathTimeLaw::kConstantSpeed, 3, 2, 1), 2);
  EXPECT_DOUBLE_EQ(PathArcLength(PathTimeLaw::kConstantSpeed, 3, 2, 2), 3);
  EXPECT_DOUBLE_EQ(PathSpeed(PathTimeLaw::kConstantSpeed, 3, 2, 1), 2);
  EXPECT_DOUBLE_EQ(PathSpeed(PathTimeLaw::kConstantSpeed, 3, 2, 1.5), 0);
  EXPECT_NEAR(PathArcLength(PathTimeLaw::kExponential, 3, 2, 0.5), 3 * (1 - std::exp(-1.0)), 1e-15);
  EXPECT_NEAR(PathSpeed(PathTimeLaw::kExponential, 3, 2, 0.5), 6 * std::exp(-1.0), 1e-15);
  EXPECT_EQ(TimeLawOf(Flow::kFiniteTime), PathTimeLaw::kConstantSpeed);
  EXPECT_EQ(TimeLawOf(Flow::kNaturalGradient), PathTimeLaw::kExponential);
}

// ------------------------------------------------------------- pull-back
Eigen::Vector2d ShearX(const Eigen::Vector2d& z) { return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x())); }

TEST(SphereWorldPlan, ShearMapPullBackFollowsTheZPath) {
  const ShearMap g;
  const SphereWorldSet set =
      MakeSet(Eigen::Vector2d(0, 0), 2.0, {{Eigen::Vector2d(0.0, 0.0), 0.4}, {Eigen::Vector2d(0.9, 0.6), 0.3}});
  const SphereWorldGraph graph(set, Margin(1e-3));
  const std::vector<Eigen::Vector2d> zs = {{-1.2, 0.1}, {-0.5, -1.0}, {0.3, 1.2}};
  const std::vector<Eigen::Vector2d> zg = {{1.3, 0.2}, {1.5, 0.9}, {0.1, -0.9}, {-0.9, 0.0}};
  Eigen::Matrix2Xd starts(2, 3), goals(2, 4);
  for (int i = 0; i < 3; ++i) starts.col(i) = ShearX(zs[static_cast<size_t>(i)]);
  for (int j = 0; j < 4; ++j) goals.col(j) = ShearX(zg[static_cast<size_t>(j)]);
  // A normalisation that is not the identity: world = (model - offset) / scale.
  const Normalization n = Normalization::FromLists({2.0, 0.5}, {0.1, -0.2}, 2);
  const Eigen::Matrix2Xd starts_world = n.ToWorld(Eigen::MatrixXd(starts)),
                         goals_world = n.ToWorld(Eigen::MatrixXd(goals));
  for (Flow flow : {Flow::kFiniteTime, Flow::kNaturalGradient}) {
    PlanOptions o;
    o.flow = flow;
    o.lambda = 1.5;
    o.t_final = 8;
    o.samples = 401;
    o.path_chord_relative = 1e-4;  // chords of 0.01% of the path: the length error is quadratic in the chord
    PlanStats stats;
    std::vector<ZPath> paths;
    const std::vector<Trajectory> plans =
        PlanSphereWorldPairs(g, n, graph, starts_world, goals_world, o, &stats, &paths);
    ASSERT_EQ(plans.size(), 12u);
    EXPECT_EQ(stats.trajectories, 12);
    for (size_t p = 0; p < plans.size(); ++p) {
      const Trajectory& tr = plans[p];
      const ZPath& path = paths[p];
      EXPECT_NEAR(path.length, graph.ShortestPath(zs[p / 4], zg[p % 4]).length, 1e-12);
      EXPECT_DOUBLE_EQ(tr.z_distance, path.length);
      ExpectPathInZ(set, graph.margin(), path, 4000);
      for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
        const double s = PathArcLength(TimeLawOf(flow), path.length, o.lambda, tr.t(k));
        EXPECT_LE((tr.z.col(k) - path.At(s)).norm(), 1e-12);
        // The closed-form inverse: x(t) = g^{-1}(z(t)), and g(x(t)) = z(t).
        const Eigen::Vector2d x_model = n.ToModel(Eigen::VectorXd(tr.x_world.col(k)));
        EXPECT_LE((x_model - ShearX(tr.z.col(k))).norm(), 1e-12 * std::max(1.0, x_model.norm()));
        EXPECT_LE((g.Evaluate(Eigen::VectorXd(x_model)) - Eigen::VectorXd(tr.z.col(k))).norm(), 1e-12);
        // The velocity pushes forward to zdot = sdot times the unit tangent.
        const Eigen::Vector2d v_model = tr.velocity_world.col(k).cwiseProduct(n.scale);
        const Eigen::Vector2d zdot = g.Jacobian(x_model) * v_model;
        EXPECT_NEAR(zdot.norm(), PathSpeed(TimeLawOf(flow), path.length, o.lambda, tr.t(k)), 1e-9);
      }
      EXPECT_LE(tr.max_inverse_residual, 1e-14);
      EXPECT_LE(tr.max_pushforward_residual, 1e-12);
      if (flow == Flow::kFiniteTime) {
        ASSERT_TRUE(tr.finite_time_arrival);
        EXPECT_DOUBLE_EQ(*tr.finite_time_arrival, path.length / o.lambda);
        ASSERT_TRUE(tr.arrival_time);
        EXPECT_LE(*tr.arrival_time, *tr.finite_time_arrival + 1e-9);
        EXPECT_LE(tr.final_error, 1e-12);
      }
      // Path length and largest speed against the closed-form x-path sampled
      // densely (20,000 points by arc length up to where the time law got by t_final).
      const double s_end = PathArcLength(TimeLawOf(flow), path.length, o.lambda, o.t_final);
      const Eigen::VectorXd s = Eigen::VectorXd::LinSpaced(20001, 0.0, s_end);
      double dense_length = 0, dense_speed = 0;
      size_t hint = 0;
      Eigen::Vector2d previous;
      for (Eigen::Index q = 0; q < s.size(); ++q) {
        Eigen::Vector2d tangent;
        const Eigen::Vector2d z = path.At(s(q), &hint, &tangent);
        const Eigen::Vector2d xw = n.ToWorld(Eigen::VectorXd(ShearX(z)));
        if (q > 0) dense_length += (xw - previous).norm();
        previous = xw;
        if (flow == Flow::kFiniteTime && q + 1 < s.size()) {
          const Eigen::Vector2d v = g.Jacobian(ShearX(z)).partialPivLu().solve(Eigen::VectorXd(o.lambda * tangent));
          dense_speed = std::max(dense_speed, v.cwiseQuotient(n.scale).norm());
        }
      }
      EXPECT_LE(tr.path_length, dense_length * (1 + 1e-9));
      EXPECT_GE(tr.path_length, dense_length * (1 - 1e-5));
      if (flow == Flow::kFiniteTime) {
        // Both are maxima over samples of the same speed: close, neither a bound of the other.
        EXPECT_NEAR(tr.max_speed, dense_speed, 1e-3 * dense_speed);
      }
      EXPECT_GT(tr.path_points, tr.t.size() - 1);
    }
  }
  // A start whose image lies in a disk is refused naming it.
  Eigen::Matrix2Xd bad = starts_world;
  bad.col(1) = n.ToWorld(Eigen::VectorXd(ShearX(Eigen::Vector2d(0.9, 0.65))));
  ExpectError([&] { PlanSphereWorldPairs(g, n, graph, bad, goals_world); }, ExitCode::kDataError, "start 1 (");
  ExpectError([&] { PlanSphereWorldPairs(g, n, graph, bad, goals_world); }, ExitCode::kDataError,
              "is not in the sphere world Z: inside disk 1 with its clearance margin");
}

TEST(SphereWorldPlan, BiLipNetWarmStartedPullBackMatchesTheZPath) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const Normalization n = Normalization::Identity(2);
  const Eigen::Vector2d c0 = net->Evaluate(Eigen::VectorXd(Eigen::Vector2d(0.5, 0.5)));
  PointBatch corners(2, 4), zc;
  corners << 0.1, 0.9, 0.1, 0.9, 0.1, 0.1, 0.9, 0.9;
  net->Evaluate(corners, &zc);
  double R = 0;
  for (int i = 0; i < 4; ++i) R = std::max(R, (zc.col(i) - c0).norm());
  const SphereWorldSet set =
      MakeSet(c0, 1.2 * R, {{c0, 0.25 * R}, {c0 + Eigen::Vector2d(0.55 * R, 0.3 * R), 0.15 * R}});
  const SphereWorldGraph graph(set);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  Eigen::Matrix2Xd starts(2, 6), goals(2, 5);
  auto draw = [&](Eigen::Matrix2Xd* m) {
    for (Eigen::Index i = 0; i < m->cols();) {
      const Eigen::Vector2d x(u(rng), u(rng));
      if (graph.Inadmissible(net->Evaluate(Eigen::VectorXd(x))).empty()) m->col(i++) = x;
    }
  };
  draw(&starts);
  draw(&goals);
  PlanOptions o;
  o.flow = Flow::kFiniteTime;
  o.samples = 201;
  o.t_final = 2 * R * 4;
  std::vector<ZPath> paths;
  PlanStats stats;
  const std::vector<Trajectory> plans = PlanSphereWorldPairs(*net, n, graph, starts, goals, o, &stats, &paths);
  ASSERT_EQ(plans.size(), 30u);
  EXPECT_GT(stats.inverses, 0);
  int around = 0;
  for (size_t p = 0; p < plans.size(); ++p) {
    const Trajectory& tr = plans[p];
    PointBatch gx;
    net->Evaluate(tr.x_world, &gx);
    for (Eigen::Index k = 0; k < tr.t.size(); ++k)
      ASSERT_LE((gx.col(k) - tr.z.col(k)).norm(), 1e-10 * std::max(1.0, tr.z.col(k).norm())) << p << " " << k;
    // Every sample in Z with the margin (arc points sit on the inflated circle, up to rounding).
    for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
      ASSERT_LT((tr.z.col(k) - c0).norm(), set.ball_radius);
      for (const SphereWorldDisk& d : set.world.disks)
        ASSERT_GE((tr.z.col(k) - d.center).norm(), d.radius + graph.margin() - 1e-12) << p << " " << k;
    }
    EXPECT_LE(tr.final_error, 1e-9);
    ASSERT_TRUE(tr.arrival_time);
    if (paths[p].pieces.size() > 1) ++around;
  }
  EXPECT_GT(around, 0);  // some pairs go round a disk
  // A share of whole blocks (plan --shard) gives the same trajectories, bit for bit.
  const Eigen::Index K = PairBlockSize(30);
  std::vector<Eigen::Index> share;
  for (Eigen::Index p = K; p < std::min<Eigen::Index>(30, 3 * K); ++p) share.push_back(p);
  const std::vector<Trajectory> part = PlanSphereWorldPairList(*net, n, graph, starts, goals, share, o);
  ASSERT_EQ(part.size(), share.size());
  for (size_t q = 0; q < share.size(); ++q) {
    const Trajectory& a = part[q];
    const Trajectory& b = plans[static_cast<size_t>(share[q])];
    EXPECT_EQ(a.x_world, b.x_world) << share[q];
    EXPECT_EQ(a.velocity_world, b.velocity_world) << share[q];
    EXPECT_EQ(a.path_length, b.path_length) << share[q];
    EXPECT_EQ(a.arrival_time, b.arrival_time) << share[q];
  }
  EXPECT_THROW(PlanSphereWorldPairList(*net, n, graph, starts, goals, {1, 2}, o), Error);
}

}  // namespace
}  // namespace diffeocert
