// planner/speed_limit.h against closed forms: a path at constant speed, and
// the natural gradient flow's exponential approach (x(t) = L (1 - e^{-lambda t})
// along a line), whose speed-limited clock has a closed form.
#include <diffeocert/planner/speed_limit.h>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace diffeocert::planner {
namespace {

// A path along the direction (2, 1) at distance x(t) from the origin.
Trajectory Line(int n, double t_final, const std::function<double(double)>& x,
                const std::function<double(double)>& speed) {
  Trajectory tr;
  tr.t = Eigen::VectorXd::LinSpaced(n, 0.0, t_final);
  tr.x_world.resize(2, n);
  tr.velocity_world.resize(2, n);
  tr.z = Eigen::Matrix2Xd::Zero(2, n);
  for (int k = 0; k < n; ++k) {
    tr.velocity_world.col(k) = speed(tr.t(k)) * Eigen::Vector2d(2, 1).normalized();
    tr.x_world.col(k) = x(tr.t(k)) * Eigen::Vector2d(2, 1).normalized();
    tr.max_speed = std::max(tr.max_speed, speed(tr.t(k)));
  }
  return tr;
}

TEST(SpeedLimit, ConstantSpeedAboveTheLimitStretchesTheClockByTheRatio) {
  Trajectory tr = Line(
      201, 2.0, [](double t) { return 5 * t; }, [](double) { return 5.0; });
  const Eigen::Matrix2Xd x = tr.x_world;
  tr.arrival_time = 1.5;
  LimitSpeed(1.0, &tr);
  for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
    EXPECT_NEAR(tr.t(k), 5 * 2.0 * static_cast<double>(k) / 200, 1e-12) << k;
    EXPECT_NEAR(tr.velocity_world.col(k).norm(), 1.0, 1e-15);
  }
  EXPECT_EQ(tr.x_world, x);  // the same path
  EXPECT_NEAR(*tr.arrival_time, 7.5, 1e-12);
  EXPECT_EQ(tr.max_speed, 1.0);
}

// lambda = 1, L = 20, V = 1: the speed 20 e^{-t} exceeds V until s* = ln 20,
// so tau(t) = 20 (1 - e^{-t}) before s* and 19 + t - ln 20 after it.
TEST(SpeedLimit, ExponentialApproachMatchesTheClosedFormClock) {
  const double L = 20, s_star = std::log(20.0);
  Trajectory tr = Line(
      2001, 10.0, [&](double t) { return L * (1 - std::exp(-t)); }, [&](double t) { return L * std::exp(-t); });
  const Eigen::Matrix2Xd x = tr.x_world, v = tr.velocity_world;
  tr.arrival_time = 8.0;
  LimitSpeed(1.0, &tr);
  double worst = 0;
  for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
    const double t = 10.0 * static_cast<double>(k) / 2000;
    const double exact = t <= s_star ? L * (1 - std::exp(-t)) : 19 + t - s_star;
    worst = std::max(worst, std::abs(tr.t(k) - exact));
    EXPECT_LE(tr.velocity_world.col(k).norm(), 1.0 + 1e-15) << k;
    // The same direction, the original speed where it is below V.
    EXPECT_NEAR(tr.velocity_world.col(k).dot(v.col(k).normalized()), tr.velocity_world.col(k).norm(), 1e-12);
    if (t > s_star + 0.01) {
      EXPECT_NEAR(tr.velocity_world.col(k).norm(), v.col(k).norm(), 1e-15);
    }
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(*tr.arrival_time, 19 + 8 - s_star, 1e-3);
  EXPECT_EQ(tr.x_world, x);
  // The clock only grows, and never runs slower than the flow's.
  for (Eigen::Index k = 1; k < tr.t.size(); ++k) EXPECT_GE(tr.t(k) - tr.t(k - 1), 10.0 / 2000 * (1 - 1e-12));
}

// Few samples: the fast part's clock is its length / V, exact at every sample
// before the limit is reached; the step across it errs by less than its dt.
TEST(SpeedLimit, CoarseSamplesKeepTheFastClockExact) {
  const double L = 20, s_star = std::log(20.0);
  Trajectory tr = Line(
      41, 10.0, [&](double t) { return L * (1 - std::exp(-t)); }, [&](double t) { return L * std::exp(-t); });
  LimitSpeed(1.0, &tr);
  for (Eigen::Index k = 0; k < tr.t.size(); ++k) {
    const double t = 0.25 * static_cast<double>(k);
    const double exact = t <= s_star ? L * (1 - std::exp(-t)) : 19 + t - s_star;
    if (t <= s_star)
      EXPECT_NEAR(tr.t(k), exact, 1e-12) << k;
    else
      EXPECT_NEAR(tr.t(k), exact, 0.25) << k;
  }
}

// The step's path length where the planner gives it: a path that bends
// between its samples (twice the chord) takes twice the chord's time at V.
TEST(SpeedLimit, StepLengthBeyondTheChordSetsTheFastClock) {
  Trajectory tr = Line(
      11, 1.0, [](double t) { return 5 * t; }, [](double) { return 10.0; });
  tr.step_length = Eigen::VectorXd::Constant(11, 1.0);  // 2 x the chord 0.5
  tr.step_length(0) = 0;
  LimitSpeed(1.0, &tr);
  for (Eigen::Index k = 0; k < tr.t.size(); ++k) EXPECT_NEAR(tr.t(k), 1.0 * static_cast<double>(k), 1e-12) << k;
  // Shorter than the chord (an edited part) or NaN: the chord.
  Trajectory short_steps = Line(
      11, 1.0, [](double t) { return 5 * t; }, [](double) { return 10.0; });
  short_steps.step_length = Eigen::VectorXd::Constant(11, 0.1);
  short_steps.step_length(3) = std::nan("");
  LimitSpeed(1.0, &short_steps);
  for (Eigen::Index k = 0; k < short_steps.t.size(); ++k)
    EXPECT_NEAR(short_steps.t(k), 0.5 * static_cast<double>(k), 1e-12) << k;
}

TEST(SpeedLimit, CertifiedRateIsTheSlowerOfLambdaAndTheLimitOverTheBound) {
  // V / S rounded down (a lower bound of the rate), one step below the nearest double.
  EXPECT_EQ(CertifiedRateWithSpeedLimit(1.0, 1.0, 200.0), std::nextafter(1.0 / 200, 0.0));
  EXPECT_LT(CertifiedRateWithSpeedLimit(1.0, 1.0, 200.0), 1.0 / 200);
  EXPECT_EQ(CertifiedRateWithSpeedLimit(0.001, 1.0, 200.0), 0.001);
}

}  // namespace
}  // namespace diffeocert::planner
