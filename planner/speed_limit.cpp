#include <diffeocert/planner/speed_limit.h>

#include <algorithm>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert::planner {

void LimitSpeed(double speed_limit, Trajectory* tr) {
  DC_THROW_UNLESS(speed_limit > 0 && std::isfinite(speed_limit));
  const Eigen::Index N = tr->t.size();
  DC_THROW_UNLESS(tr->x_world.cols() == N && tr->velocity_world.cols() == N);
  if (N == 0) return;
  // dtau/dt = max(1, |f| / V) at each sample.
  const Eigen::VectorXd stretch = (tr->velocity_world.colwise().norm() / speed_limit).cwiseMax(1.0).transpose();
  // Each step: where the flow is faster than V at both ends the robot covers
  // the step's path length L at V (L / V, exact when it stays faster in
  // between); slower at both ends, the flow's own dt; across the limit the
  // trapezoid, kept between those two and dt + L / V (the step's exact time
  // lies in [max(dt, L / V), dt + L / V]). L is the refined path's length of
  // the step where the planner gives it (a chord can cut the corners of a
  // relu map's path), never below the chord.
  const bool lengths = tr->step_length.size() == N;
  Eigen::VectorXd tau(N);
  tau(0) = tr->t(0);
  for (Eigen::Index k = 1; k < N; ++k) {
    const double dt = tr->t(k) - tr->t(k - 1);
    const double chord = (tr->x_world.col(k) - tr->x_world.col(k - 1)).norm();
    const double L = lengths && tr->step_length(k) > chord ? tr->step_length(k) : chord;  // NaN: the chord
    const double lower = std::max(dt, L / speed_limit);
    const bool fast_a = stretch(k - 1) > 1, fast_b = stretch(k) > 1;
    double step = lower;
    if (fast_a != fast_b)
      step = std::clamp(0.5 * dt * (stretch(k - 1) + stretch(k)), lower, std::max(lower, dt + L / speed_limit));
    tau(k) = tau(k - 1) + step;
  }
  // An event time between samples (the arrival, bisected in the flow's time)
  // follows the clock linearly within its step.
  auto clock = [&](double t) {
    if (t <= tr->t(0)) return tau(0) + (t - tr->t(0));
    for (Eigen::Index k = 1; k < N; ++k)
      if (t <= tr->t(k)) {
        const double dt = tr->t(k) - tr->t(k - 1);
        const double w = dt > 0 ? (t - tr->t(k - 1)) / dt : 1.0;
        return tau(k - 1) + w * (tau(k) - tau(k - 1));
      }
    return tau(N - 1) + (t - tr->t(N - 1));
  };
  if (tr->arrival_time) tr->arrival_time = clock(*tr->arrival_time);
  if (tr->finite_time_arrival) tr->finite_time_arrival = clock(*tr->finite_time_arrival);
  tr->velocity_world.array().rowwise() /= stretch.transpose().array();
  tr->t = tau;
  tr->max_speed = std::min(tr->max_speed, speed_limit);
}

Eigen::Vector2d CapWorldSpeed(const Eigen::Vector2d& f_model, const Eigen::Vector2d& scale, double speed_limit) {
  if (!(speed_limit > 0)) return f_model;
  const double speed = f_model.cwiseQuotient(scale).norm();  // world units per second
  return speed > speed_limit ? Eigen::Vector2d(f_model * (speed_limit / speed)) : f_model;
}

double CertifiedRateWithSpeedLimit(double lambda, double speed_limit, double speed_per_lambda) {
  DC_THROW_UNLESS(lambda > 0 && speed_limit > 0 && speed_per_lambda > 0);
  // A lower bound: the quotient rounded down, so that rounding never states a faster rate.
  return std::min(lambda, std::nextafter(speed_limit / speed_per_lambda, 0.0));
}

}  // namespace diffeocert::planner
