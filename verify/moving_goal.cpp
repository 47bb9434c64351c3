#include <diffeocert/verify/moving_goal.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

double MovingGoalBound::Bound(double e0, double t) const {
  return kappa * (e0 * std::exp(-lambda * t) + goal_speed_bound / lambda);
}

std::string MovingGoalBound::Statement() const {
  std::ostringstream s;
  s << "Thm 2: for x(0) and x*(t) in X' with |dx*/dt| <= b = " << goal_speed_bound
    << " (world units/s), the natural gradient flow keeps X' invariant and |x(t) - x*(t)| <= kappa (|e(0)| "
       "e^{-lambda t} + b / lambda) with kappa = "
    << kappa << " (" << kappa_source << "), lambda = " << lambda << ": tracking floor kappa b / lambda = " << Floor();
  return s.str();
}

double WorldKappa(double model_kappa, const Normalization& n) {
  const Eigen::VectorXd s = n.scale.cwiseAbs();
  // |g(a) - g(b)| <= nu |D (a - b)| <= nu max|s| |a - b| and >= mu min|s| |a - b| in world coordinates.
  return RoundUp(model_kappa * (s.maxCoeff() / s.minCoeff()), 4);
}

double StructuralKappa(const DiffeoMap& map, const Normalization& n) {
  const auto b = map.structural_bounds();
  if (!b || !(b->mu > 0)) return 0;
  return WorldKappa(RoundUp(b->nu / b->mu, 4), n);
}

TrackingCheck CheckTracking(const MovingGoalBound& bound, const MovingGoalTrajectory& m, const DiffeoMap& map,
                            const Normalization& n) {
  const Trajectory& tr = m.trajectory;
  const Eigen::Index N = tr.t.size();
  TrackingCheck c;
  c.samples = static_cast<int>(N);
  if (N == 0) return c;
  const double e0 = m.tracking_error(0);
  // z-space: the goal's image along the samples, its largest sampled speed.
  PointBatch zg;
  map.Evaluate(n.ToModel(Eigen::MatrixXd(m.goal_world)), &zg);
  double zspeed = 0;
  for (Eigen::Index k = 0; k + 1 < N; ++k)
    zspeed = std::max(zspeed, (zg.col(k + 1) - zg.col(k)).norm() / (tr.t(k + 1) - tr.t(k)));
  const double ez0 = (tr.z.col(0) - zg.col(0)).norm();
  for (Eigen::Index k = 0; k < N; ++k) {
    const double e = m.tracking_error(k);
    c.max_error = std::max(c.max_error, e);
    const double b = bound.Bound(e0, tr.t(k));
    const double ratio = b > 0 ? e / b : (e > 0 ? INFINITY : 0.0);
    if (ratio > c.max_ratio) {
      c.max_ratio = ratio;
      c.at_time = tr.t(k);
    }
    const double decay = std::exp(-bound.lambda * tr.t(k));
    const double zb = ez0 * decay + (1 - decay) * zspeed / bound.lambda;
    const double ez = (tr.z.col(k) - zg.col(k)).norm();
    if (zb > 0) c.z_max_ratio = std::max(c.z_max_ratio, ez / zb);
  }
  c.final_error = m.tracking_error(N - 1);
  return c;
}

bool MovingGoalOptions::IsValid(std::string* error) const {
  if (!(goal_speed_bound > 0) || !std::isfinite(goal_speed_bound))
    return Invalid(error, "moving goal: goal_speed_bound must be a positive number");
  if (!(lambda > 0) || !std::isfinite(lambda)) return Invalid(error, "moving goal: lambda must be a positive number");
  if (!(path_radius_fraction > 0 && path_radius_fraction < 1))
    return Invalid(error, "moving goal: path_radius_fraction must be in (0, 1)");
  if (path_points < 8 || samples < 2) return Invalid(error, "moving goal: path_points >= 8 and samples >= 2 needed");
  return true;
}

MovingGoalResult CheckMovingGoal(const DiffeoMap& map, const Normalization& n, const Eigen::Vector2d& center,
                                 double radius, double kappa, const std::string& kappa_source, bool kappa_certified,
                                 const MovingGoalOptions& o) {
  ThrowUnlessValid(o);
  DC_THROW_UNLESS(radius > 0 && kappa >= 0);
  const auto start = std::chrono::steady_clock::now();
  MovingGoalResult r;
  r.bound = {kappa, kappa_source, kappa_certified, o.goal_speed_bound, o.lambda};
  // The test path: a circle inside the ball, pulled back, run at speed b.
  const int M = o.path_points;
  PointBatch zc(2, M + 1);
  for (int i = 0; i <= M; ++i) {
    const double a = 2 * M_PI * i / M;
    zc.col(i) = center + o.path_radius_fraction * radius * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  const Eigen::Matrix2Xd xw = n.ToWorld(map.Inverse(zc));
  GoalPath path;
  path.source = "test goal path";
  path.t.resize(M + 1);
  path.x_world = xw;
  path.t(0) = 0;
  for (int i = 1; i <= M; ++i) {
    // Equal speed b on every segment; a zero-length segment (cannot happen for
    // a homeomorphism, but rounding) still advances time.
    const double len = (xw.col(i) - xw.col(i - 1)).norm();
    path.t(i) = path.t(i - 1) + std::max(len / o.goal_speed_bound, 1e-12);
  }
  const double lap = path.t(M);
  r.t_final = std::max(5.0, std::min(lap * o.lambda, 50.0)) / o.lambda;
  std::ostringstream d;
  d << "goal at speed b along g^{-1}(c + " << o.path_radius_fraction << " r (cos s, sin s)) (one lap: " << lap
    << " s), start g^{-1}(c - 0.9 r e1), " << o.samples << " samples over " << r.t_final << " s";
  r.test_path = d.str();
  const Eigen::Vector2d zs = center - 0.9 * radius * Eigen::Vector2d::UnitX();
  r.start_world = n.ToWorld(Eigen::VectorXd(map.Inverse(PointBatch(zs)).col(0)));
  PlanOptions po;
  po.lambda = o.lambda;
  po.t_final = r.t_final;
  po.samples = o.samples;
  const MovingGoalTrajectory m = PlanMovingGoal(map, n, r.start_world, path, po);
  r.sampled = CheckTracking(r.bound, m, map, n);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
