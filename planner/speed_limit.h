// A robot's top speed without slowing the whole path: the flow xdot = f(x)
// scaled by s(x) = min(1, V / |f(x)|) > 0. A positive scalar factor keeps the
// flow's orbits (the same path through the same points, so Thm 1's safety of
// the path carries over unchanged) and only changes the clock: speed is
// min(|f|, V) <= V, and where |f| <= V (near the goal) the flow is the
// original one, with its rate lambda. Globally the scaled flow is never
// slower than the flow at lambda' = min(lambda, V / S) with S >= sup |f| / lambda
// over X' (the certificate's velocity bound per unit lambda): the rate that
// certify --max-speed V chooses, which slows every path everywhere.
#pragma once

#include <diffeocert/planner/trajectories.h>

namespace diffeocert::planner {

// Re-stamps `tr` on the scaled flow's clock: t_k becomes tau_k, the time the
// scaled flow takes to reach x(t_k); velocity_world becomes f min(1, V / |f|);
// max_speed becomes min(max_speed, V); arrival times follow the clock. x_world,
// z and the path are unchanged. tau integrates dtau/dt = max(1, |f| / V) step
// by step: the step's path length L / V where the flow is faster than V at
// both of its samples, dt where slower at both, and across the limit the
// trapezoid kept within [max(dt, L / V), dt + L / V], the exact step's range.
// L is tr->step_length(k) when it has the samples' size (the refined path;
// a trapezoid of |f| missed by 7% on the shipped corridor model, whose flow
// reaches 6,000 m/s between samples near some starts), else the chord.
// Requires speed_limit > 0 and finite (DC_THROW_UNLESS).
void LimitSpeed(double speed_limit, Trajectory* tr);

// The scaled flow's certified global rate, min(lambda, V / speed_per_lambda):
// |z(tau) - z*| <= |z0 - z*| exp(-rate tau), since s(x) >= V / (lambda S) on X'.
// The field value f (model coordinates, x_model = scale x_world + offset)
// scaled by min(1, V / |f|_world): the robot at its top speed V, as the
// closed loop and the sphere world's feedback integrate it. V <= 0: f.
Eigen::Vector2d CapWorldSpeed(const Eigen::Vector2d& f_model, const Eigen::Vector2d& scale, double speed_limit);

double CertifiedRateWithSpeedLimit(double lambda, double speed_limit, double speed_per_lambda);

}  // namespace diffeocert::planner
