// The navigation-function feedback on a sphere world
// (planner/sphere_world_feedback.h): its gradient against central
// differences, the field's outward component on the boundary of Z_m (must be
// < 0), and closed-loop runs through the shear map from sampled starts that
// must stay in Z_m at every observation, decrease phi, and reach the goal.
#include <diffeocert/planner/sphere_world_feedback.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert {
namespace {

SphereWorldSet TwoDisks() {
  SphereWorldSet s;
  s.ball_center = Eigen::Vector2d(0.2, -0.1);
  s.ball_radius = 2.0;
  for (const auto& [c, r] : {std::pair<Eigen::Vector2d, double>{{0.0, 0.0}, 0.45}, {{0.9, 0.7}, 0.3}}) {
    SphereWorldDisk d;
    d.center = c;
    d.radius = r;
    s.world.disks.push_back(d);
  }
  return s;
}

Eigen::Vector2d ShearX(const Eigen::Vector2d& z) { return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x())); }

TEST(SphereWorldFeedback, GradientMatchesCentralDifferences) {
  const SphereWorldGraph graph(TwoDisks());
  const NavigationFunction phi(graph, Eigen::Vector2d(1.2, -0.6), 6);
  EXPECT_NEAR(phi.Value(Eigen::Vector2d(1.2, -0.6)), 0.0, 1e-15);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.6, 1.8);
  int checked = 0;
  while (checked < 200) {
    const Eigen::Vector2d z(u(rng), u(rng));
    if (!graph.Inadmissible(z).empty()) continue;
    const double h = 1e-6;
    const Eigen::Vector2d fd((phi.Value(z + Eigen::Vector2d(h, 0)) - phi.Value(z - Eigen::Vector2d(h, 0))) / (2 * h),
                             (phi.Value(z + Eigen::Vector2d(0, h)) - phi.Value(z - Eigen::Vector2d(0, h))) / (2 * h));
    EXPECT_NEAR((phi.Gradient(z) - fd).norm(), 0.0, 1e-6 * std::max(1.0, fd.norm())) << z.transpose();
    EXPECT_LT(phi.Value(z), 1.0);
    EXPECT_GT(phi.Beta(z), 0.0);
    ++checked;
  }
}

TEST(SphereWorldFeedback, FieldPointsIntoZOnItsBoundary) {
  const SphereWorldSet set = TwoDisks();
  const SphereWorldGraph graph(set);
  const NavigationFunction phi(graph, Eigen::Vector2d(-1.0, 0.8), 6);
  // Outward normal of Z_m: into each disk, away from c_0 on the ball.
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const double a = 2 * M_PI * i / 2000;
    const Eigen::Vector2d e(std::cos(a), std::sin(a));
    EXPECT_LT((-phi.Gradient(set.ball_center + set.ball_radius * e)).dot(e), 0.0);
    for (int d = 0; d < graph.disks(); ++d) {
      const Eigen::Vector2d z = set.world.disks[static_cast<size_t>(d)].center + graph.inflated_radius(d) * e;
      EXPECT_LT((-phi.Gradient(z)).dot(-e), 0.0) << "disk " << d << " angle " << a;
      EXPECT_NEAR(phi.Value(z), 1.0, 1e-9);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4000);
}

TEST(SphereWorldFeedback, ClosedLoopFromSampledStartsStaysInZAndConverges) {
  const ShearMap g;
  const SphereWorldSet set = TwoDisks();
  const SphereWorldGraph graph(set);
  const Normalization n = Normalization::Identity(2);
  const Eigen::Vector2d z_goal(1.3, -0.8);
  const NavigationFunction phi(graph, z_goal, 6);
  FeedbackOptions o;
  // Far from the goal phi is flat (close to 1): a fast rate, a long horizon.
  o.lambda = 40;
  o.exponent = 6;
  o.integration.absolute_tolerance = o.integration.relative_tolerance = 1e-9;
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(1001, 0.0, 200.0);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  int runs = 0;
  while (runs < 24) {
    const Eigen::Vector2d z0 = set.ball_center + 1.9 * Eigen::Vector2d(u(rng), u(rng));
    if (!graph.Inadmissible(z0).empty()) continue;
    const ClosedLoopTrajectory tr = IntegrateSphereWorldFeedback(g, n, graph, ShearX(z0), ShearX(z_goal), times, o);
    double previous = 2;
    for (Eigen::Index k = 0; k < times.size(); ++k) {
      const Eigen::Vector2d z = g.Evaluate(Eigen::VectorXd(tr.x_world.col(k)));
      ASSERT_LT((z - set.ball_center).norm(), set.ball_radius) << runs << " " << k;
      for (int d = 0; d < graph.disks(); ++d)
        ASSERT_GT((z - set.world.disks[static_cast<size_t>(d)].center).norm(), graph.inflated_radius(d))
            << runs << " " << k;
      const double v = phi.Value(z);
      EXPECT_LE(v, previous + 1e-9) << "phi increased, run " << runs << " sample " << k;
      previous = v;
    }
    const Eigen::Vector2d z_end = g.Evaluate(Eigen::VectorXd(tr.x_world.col(times.size() - 1)));
    EXPECT_LT((z_end - z_goal).norm(), 1e-4) << "start z " << z0.transpose();
    ++runs;
  }
  // Refusals.
  EXPECT_THROW(IntegrateSphereWorldFeedback(g, n, graph, ShearX(Eigen::Vector2d(0.1, 0.1)), ShearX(z_goal), times, o),
               Error);
  o.exponent = 0.5;
  EXPECT_THROW(IntegrateSphereWorldFeedback(g, n, graph, ShearX(Eigen::Vector2d(-1, -1)), ShearX(z_goal), times, o),
               Error);
}

// At a top speed V the feedback's field is scaled by min(1, V / |xdot|): the
// same orbit (every scaled sample on the unscaled run's dense polyline), never
// faster than V between samples, and it still reaches the goal.
TEST(SphereWorldFeedback, AtATopSpeedFollowsTheSameOrbitAtMostThatFast) {
  const ShearMap g;
  const SphereWorldSet set = TwoDisks();
  const SphereWorldGraph graph(set);
  Normalization n = Normalization::Identity(2);
  n.scale = Eigen::Vector2d(1.0, 0.5);  // x_model = (x, y / 2): the limit is on the world's speed
  const Eigen::Vector2d z_goal(1.3, -0.8), z0(-1.2, 0.9);
  FeedbackOptions o;
  o.lambda = 40;
  o.exponent = 6;
  o.integration.absolute_tolerance = o.integration.relative_tolerance = 1e-10;
  auto world = [&](const Eigen::Vector2d& z) { return n.ToWorld(Eigen::VectorXd(ShearX(z))); };
  const Eigen::VectorXd dense = Eigen::VectorXd::LinSpaced(100001, 0.0, 200.0);
  const ClosedLoopTrajectory free = IntegrateSphereWorldFeedback(g, n, graph, world(z0), world(z_goal), dense, o);
  double top = 0;
  for (Eigen::Index k = 1; k < dense.size(); ++k)
    top = std::max(top, (free.x_world.col(k) - free.x_world.col(k - 1)).norm() / (dense(k) - dense(k - 1)));
  FeedbackOptions limited = o;
  limited.speed_limit = top / 4;
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(40001, 0.0, 400.0);
  const ClosedLoopTrajectory tr = IntegrateSphereWorldFeedback(g, n, graph, world(z0), world(z_goal), times, limited);
  double fastest = 0, off_orbit = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    if (k > 0)
      fastest = std::max(fastest, (tr.x_world.col(k) - tr.x_world.col(k - 1)).norm() / (times(k) - times(k - 1)));
    if (k % 40 != 0) continue;
    double nearest = HUGE_VAL;  // distance to the unscaled run's polyline
    for (Eigen::Index j = 1; j < dense.size(); ++j) {
      const Eigen::Vector2d a = free.x_world.col(j - 1), b = free.x_world.col(j), p = tr.x_world.col(k);
      const double s = (b - a).squaredNorm() > 0 ? std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0) : 0;
      nearest = std::min(nearest, (a + s * (b - a) - p).norm());
    }
    off_orbit = std::max(off_orbit, nearest);
  }
  EXPECT_LE(fastest, limited.speed_limit * (1 + 1e-4));
  EXPECT_GT(fastest, 0.9 * limited.speed_limit);  // the limit binds
  // Up to the unscaled polyline's chords (0.2 m where it is fastest): the
  // distance falls with its density (1.0e-2 at 20,001 samples, 1.0e-3 at
  // 100,001), a chord's error, not another orbit.
  EXPECT_LT(off_orbit, 2e-3) << off_orbit;
  EXPECT_LT((tr.x_world.col(times.size() - 1) - world(z_goal)).norm(), 1e-4);
  limited.speed_limit = -1;
  std::string why;
  EXPECT_FALSE(limited.IsValid(&why));
  EXPECT_NE(why.find("speed_limit"), std::string::npos) << why;
}

}  // namespace
}  // namespace diffeocert
