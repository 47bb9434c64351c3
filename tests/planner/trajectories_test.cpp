// The planner: warm-started inverses against cold ones, analytic trajectories
// against closed-loop integration (Dormand-Prince 5(4)), the finite-time
// flow's arrival at |z0 - z*| / lambda, arrival times against the shear map's
// closed-form trajectory, the moving goal against the closed-form tracking
// error of a goal moving on a straight z-line.
#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/planner/trajectories.h>

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert {
namespace {

const Normalization kIdentity = Normalization::Identity(2);

// The shear map's trajectory in closed form: x1 = z1, x2 = z2 - phi(z1).
Eigen::Vector2d ShearX(const Eigen::Vector2d& z) { return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x())); }
Eigen::Vector2d ShearZ(const Eigen::Vector2d& x) { return Eigen::Vector2d(x.x(), ShearMap::Phi(x.x()) + x.y()); }

class WarmInverseTest : public ::testing::TestWithParam<std::string> {};

TEST_P(WarmInverseTest, NextTimeSampleFromThePreviousSolution) {
  const auto net = BiLipNet::Load(testing::TestVector(GetParam() + ".safetensors"));
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.1, 0.9);
  const int N = 2000;
  PointBatch x(2, N), x_next(2, N);
  for (int i = 0; i < N; ++i) {
    x.col(i) << u(rng), u(rng);
    x_next.col(i) = x.col(i) + 1e-3 * Eigen::Vector2d(u(rng) - 0.5, u(rng) - 0.5);
  }
  PointBatch z, gx;
  net->Evaluate(x_next, &z);
  InverseStats warm, cold;
  const PointBatch xw = net->InverseFrom(z, x, InverseOptions{}, &warm);
  const PointBatch xc = net->Inverse(z, InverseOptions{}, &cold);
  net->Evaluate(xw, &gx);
  EXPECT_LE(MaxRelativeResidual(gx, z), 1e-12) << GetParam();
  EXPECT_NEAR(warm.max_relative_residual, MaxRelativeResidual(gx, z), 1e-15);
  EXPECT_EQ(warm.points, N);
  EXPECT_EQ(warm.unconverged, 0);
  // Same preimage as the cold inverse (g^{-1} is 1/mu-Lipschitz: residual / mu).
  const double mu = net->structural_bounds()->mu;
  EXPECT_LE((xw - xc).cwiseAbs().maxCoeff(), 4e-12 * std::max(1.0, z.cwiseAbs().maxCoeff()) / mu + 1e-13);
  // A near start is a few Newton steps, rarely a fallback.
  EXPECT_LT(warm.mean_newton_iterations, 4.0);
  EXPECT_LT(warm.cold_fallbacks, N / 20);
  std::printf("%s: warm start %.2f Newton steps per point, %lld of %d cold fallbacks\n", GetParam().c_str(),
              warm.mean_newton_iterations, static_cast<long long>(warm.cold_fallbacks), N);
}

TEST_P(WarmInverseTest, AFarStartFallsBackToTheColdInverse) {
  const auto net = BiLipNet::Load(testing::TestVector(GetParam() + ".safetensors"));
  const PointBatch x = (PointBatch::Random(2, 300).array() + 1.0) / 2.0;
  PointBatch z, gx;
  net->Evaluate(x, &z);
  InverseOptions o;
  o.warm_start_iterations = 1;
  InverseStats s;
  const PointBatch far = PointBatch::Constant(2, 300, 40.0);
  net->Evaluate(net->InverseFrom(z, far, o, &s), &gx);
  EXPECT_LE(MaxRelativeResidual(gx, z), 1e-12);
  EXPECT_GT(s.cold_fallbacks, 0);
}

INSTANTIATE_TEST_SUITE_P(AllModels, WarmInverseTest,
                         ::testing::Values("tv_small", "tv_lognu", "tv_uneven", "tv_paper_size"));

TEST(PlannerTest, ShearTrajectoryIsTheClosedForm) {
  const ShearMap g;
  const Eigen::Vector2d x0(0.6, -0.2), xs(-0.3, 0.25);
  PlanOptions o;
  o.lambda = 1.5;
  o.samples = 61;
  o.t_final = 6;
  const Trajectory tr = PlanTrajectory(g, kIdentity, x0, xs, o);
  const Eigen::Vector2d z0 = ShearZ(x0), zs = ShearZ(xs);
  double length = 0;
  for (int k = 0; k < o.samples; ++k) {
    const double t = tr.t(k);
    const Eigen::Vector2d z = zs + std::exp(-o.lambda * t) * (z0 - zs);
    EXPECT_LE((tr.x_world.col(k) - ShearX(z)).norm(), 1e-14) << k;
    // f = G^{-1} zdot with zdot = lambda (z* - z): x1dot = z1dot, x2dot = z2dot - phi'(z1) z1dot.
    const Eigen::Vector2d zdot = o.lambda * (zs - z);
    const Eigen::Vector2d f(zdot.x(), zdot.y() - ShearMap::PhiPrime(z.x()) * zdot.x());
    EXPECT_LE((tr.velocity_world.col(k) - f).norm(), 1e-12 * std::max(1.0, f.norm())) << k;
    if (k > 0) length += (ShearX(z) - tr.x_world.col(k - 1)).norm();
  }
  // The refined polyline's length lies between the samples' polyline and the
  // arc length (a dense closed-form polyline), within the chord criterion.
  double arc = 0;
  for (int i = 1; i <= 200000; ++i) {
    const double t0 = o.t_final * (i - 1) / 200000, t1 = o.t_final * i / 200000;
    arc +=
        (ShearX(zs + std::exp(-o.lambda * t1) * (z0 - zs)) - ShearX(zs + std::exp(-o.lambda * t0) * (z0 - zs))).norm();
  }
  EXPECT_GE(tr.path_length, length - 1e-12);
  EXPECT_LE(tr.path_length, arc + 1e-12);
  EXPECT_NEAR(tr.path_length, arc, 1e-4 * arc);
  EXPECT_GT(tr.path_points, o.samples);
  EXPECT_LE(tr.max_pushforward_residual, 1e-14);
  // Arrival: the last crossing of |x(t) - x*| = tolerance, bisected between samples.
  ASSERT_TRUE(tr.arrival_time.has_value());
  auto dist = [&](double t) { return (ShearX(zs + std::exp(-o.lambda * t) * (z0 - zs)) - xs).norm(); };
  EXPECT_NEAR(dist(*tr.arrival_time), o.arrival_tolerance, 1e-6 * o.arrival_tolerance);
  for (double t = *tr.arrival_time + 1e-3; t <= o.t_final; t += 1e-3) ASSERT_LE(dist(t), o.arrival_tolerance) << t;
  EXPECT_NEAR(tr.final_error, dist(o.t_final), 1e-14);
}

TEST(PlannerTest, PairsAreTheSingleTrajectories) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  Eigen::Matrix2Xd starts(2, 3), goals(2, 2);
  starts << 0.2, 0.5, 0.8, 0.3, 0.7, 0.4;
  goals << 0.6, 0.25, 0.5, 0.75;
  PlanOptions o;
  o.samples = 41;
  PlanStats stats;
  const std::vector<Trajectory> all = PlanPairs(*net, kIdentity, starts, goals, o, &stats);
  ASSERT_EQ(all.size(), 6u);
  EXPECT_EQ(stats.trajectories, 6);
  EXPECT_EQ(stats.inverses, 6 * 40 + stats.inverses - 6 * 40);  // at least the samples
  EXPECT_GE(stats.inverses, 6 * 40);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) {
      const Trajectory one = PlanTrajectory(*net, kIdentity, starts.col(i), goals.col(j), o);
      const Trajectory& p = all[i * 2 + j];
      EXPECT_EQ(p.start_world, Eigen::Vector2d(starts.col(i)));
      EXPECT_EQ(p.goal_world, Eigen::Vector2d(goals.col(j)));
      EXPECT_LE((p.x_world - one.x_world).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_NEAR(p.path_length, one.path_length, 1e-12);
      EXPECT_LE(p.max_inverse_residual, 1e-12);
    }
}

// plan --shard: whole blocks of pairs planned alone are the all-pairs run's
// trajectories bit for bit, and their stats add up to the whole run's.
TEST(PlannerTest, WholeBlocksOfPairsAreTheAllPairsTrajectoriesBitForBit) {
  EXPECT_EQ(PairBlockSize(1), 4);
  EXPECT_EQ(PairBlockSize(35), 4);
  EXPECT_EQ(PairBlockSize(400), 16);
  EXPECT_EQ(PairBlockSize(4096), 128);
  EXPECT_EQ(PairBlockSize(1000000), 128);
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.2, 0.8);
  Eigen::Matrix2Xd starts(2, 7), goals(2, 5);
  for (Eigen::Index i = 0; i < 7; ++i) starts.col(i) << u(rng), u(rng);
  for (Eigen::Index j = 0; j < 5; ++j) goals.col(j) << u(rng), u(rng);
  PlanOptions o;
  o.samples = 21;
  PlanStats all_stats;
  const std::vector<Trajectory> all = PlanPairs(*net, kIdentity, starts, goals, o, &all_stats);
  // 35 pairs in blocks of 4: blocks 1, 4, 7 and the rest.
  std::vector<Eigen::Index> mine, rest;
  for (Eigen::Index p = 0; p < 35; ++p) ((p / 4) % 3 == 1 ? mine : rest).push_back(p);
  PlanStats a, b;
  const std::vector<Trajectory> part = PlanPairList(*net, kIdentity, starts, goals, mine, o, &a);
  const std::vector<Trajectory> other = PlanPairList(*net, kIdentity, starts, goals, rest, o, &b);
  ASSERT_EQ(part.size(), mine.size());
  for (size_t q = 0; q < mine.size(); ++q) {
    const Trajectory& x = part[q];
    const Trajectory& y = all[static_cast<size_t>(mine[q])];
    EXPECT_TRUE(x.x_world == y.x_world) << "pair " << mine[q];
    EXPECT_EQ(x.path_length, y.path_length);
    EXPECT_EQ(x.max_inverse_residual, y.max_inverse_residual);
    EXPECT_EQ(x.max_pushforward_residual, y.max_pushforward_residual);
    EXPECT_EQ(x.arrival_time, y.arrival_time);
  }
  a.Add(b);
  EXPECT_EQ(a.trajectories, all_stats.trajectories);
  EXPECT_EQ(a.inverses, all_stats.inverses);
  EXPECT_EQ(a.cold_fallbacks, all_stats.cold_fallbacks);
  EXPECT_EQ(a.newton_iterations, all_stats.newton_iterations);
  EXPECT_EQ(a.mean_newton_iterations(), all_stats.mean_newton_iterations());
  EXPECT_GT(all_stats.newton_iterations, 0);
  // A list that is not whole blocks is a caller's bug.
  EXPECT_THROW(PlanPairList(*net, kIdentity, starts, goals, {0, 1, 2}, o), Error);
}

TEST(PlannerTest, WarmAndColdInversesGiveTheSameTrajectory) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_paper_size.safetensors"));
  PlanOptions o;
  o.samples = 51;
  const Eigen::Vector2d a(0.3, 0.6), b(0.7, 0.35);
  PlanStats warm_stats, cold_stats;
  const Trajectory warm = PlanPairs(*net, kIdentity, Eigen::Matrix2Xd(a), Eigen::Matrix2Xd(b), o, &warm_stats)[0];
  o.warm_start = false;
  const Trajectory cold = PlanPairs(*net, kIdentity, Eigen::Matrix2Xd(a), Eigen::Matrix2Xd(b), o, &cold_stats)[0];
  EXPECT_LE((warm.x_world - cold.x_world).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LE(warm.max_inverse_residual, 1e-12);
  EXPECT_LE(cold.max_inverse_residual, 1e-12);
  EXPECT_EQ(cold_stats.cold_fallbacks, cold_stats.inverses);
  EXPECT_LT(warm_stats.cold_fallbacks, warm_stats.inverses / 10);
}

// Analytic and closed loop agree to the integrator's tolerance: each
// accepted step's local error is at most tol (1 + |x|) (Boost.Odeint's error
// check with equal absolute and relative tolerance), and the z-dynamics
// contracts, so the global error stays below a small multiple of
// steps * tol (1 + |x|). On a relu map the field jumps across linear regions;
// the step control rejects the steps that straddle a kink.
void ExpectClosedLoopAgrees(const DiffeoMap& g, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double tol) {
  PlanOptions o;
  o.samples = 81;
  o.t_final = 8;
  const Trajectory an = PlanTrajectory(g, kIdentity, a, b, o);
  ClosedLoopOptions co;
  co.integration.absolute_tolerance = tol;
  co.integration.relative_tolerance = tol;
  const ClosedLoopTrajectory cl = IntegrateClosedLoop(g, kIdentity, a, FixedGoal(b), an.t, co);
  double worst = 0, size = 1;
  for (int k = 0; k < o.samples; ++k) {
    worst = std::max(worst, (cl.x_world.col(k) - an.x_world.col(k)).norm());
    size = std::max(size, 1 + an.x_world.col(k).norm());
  }
  const double bound = 4.0 * static_cast<double>(cl.steps) * tol * size;
  std::printf(
      "%s: max |x_closed_loop - x_analytic| = %.3g at tolerance %.0e (%lld steps, %lld field evaluations; "
      "%.2f of steps * tol * (1 + |x|))\n",
      g.kind().c_str(), worst, tol, static_cast<long long>(cl.steps), static_cast<long long>(cl.field_evaluations),
      worst / (bound / 4));
  EXPECT_LE(worst, bound);
  EXPECT_GT(cl.steps, 5);
}

TEST(ClosedLoopTest, AgreesWithTheAnalyticTrajectoryOnTheShearMap) {
  const ShearMap g;
  for (double tol : {1e-6, 1e-8, 1e-10})
    ExpectClosedLoopAgrees(g, Eigen::Vector2d(0.6, -0.2), Eigen::Vector2d(-0.3, 0.25), tol);
}

// The closed loop at a top speed V (the field scaled by min(1, V / |f|),
// integrated) against the analytic path re-timed by LimitSpeed (a quadrature
// of the clock over the samples): two computations of the same motion. On the
// shear map with a non-unit normalisation (the speed is the world's), where
// the flow starts at about 6 V.
TEST(ClosedLoopTest, AtATopSpeedAgreesWithTheRetimedAnalyticTrajectory) {
  const ShearMap g;
  Normalization n = Normalization::Identity(2);
  n.scale = Eigen::Vector2d(0.5, 0.25);  // x_model = (x / 2, y / 4)
  const Eigen::Vector2d a(1.2, -0.8), b(-0.6, 1.0);
  PlanOptions o;
  o.samples = 4001;
  o.t_final = 10;
  Trajectory an = PlanTrajectory(g, n, a, b, o);
  const double V = an.max_speed / 6;
  planner::LimitSpeed(V, &an);
  ClosedLoopOptions co;
  co.speed_limit = V;
  co.integration.absolute_tolerance = 1e-10;
  co.integration.relative_tolerance = 1e-10;
  const ClosedLoopTrajectory cl = IntegrateClosedLoop(g, n, a, FixedGoal(b), an.t, co);
  double worst = 0, fastest = 0;
  for (Eigen::Index k = 0; k < an.t.size(); ++k) {
    worst = std::max(worst, (cl.x_world.col(k) - an.x_world.col(k)).norm());
    if (k > 0)
      fastest = std::max(fastest, (cl.x_world.col(k) - cl.x_world.col(k - 1)).norm() / (an.t(k) - an.t(k - 1)));
  }
  EXPECT_LT(worst, 1e-4 * an.path_length) << "path length " << an.path_length;
  // (The samples are dopri5's dense output between its steps, accurate to
  // about 1e-8 here, not to the step tolerance: 1e-5 of a step's chord.)
  EXPECT_LE(fastest, V * (1 + 1e-4));
  EXPECT_GT(fastest, 0.99 * V);  // the limit binds
  // Without the limit the same clock would be far ahead of the path.
  ClosedLoopOptions free = co;
  free.speed_limit = 0;
  const ClosedLoopTrajectory fast = IntegrateClosedLoop(g, n, a, FixedGoal(b), an.t, free);
  EXPECT_GT((fast.x_world.col(400) - an.x_world.col(400)).norm(), 100 * worst);
  ClosedLoopOptions bad = co;
  bad.speed_limit = -1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("speed_limit"), std::string::npos) << why;
}

TEST(ClosedLoopTest, AgreesWithTheAnalyticTrajectoryOnReluModels) {
  for (const char* name : {"tv_small", "tv_uneven"}) {
    const auto net = BiLipNet::Load(testing::TestVector(std::string(name) + ".safetensors"));
    for (double tol : {1e-7, 1e-10})
      ExpectClosedLoopAgrees(*net, Eigen::Vector2d(0.25, 0.7), Eigen::Vector2d(0.7, 0.3), tol);
  }
}

TEST(FiniteTimeTest, ArrivesAtDistanceOverLambda) {
  const ShearMap g;
  const Eigen::Vector2d x0(0.6, -0.2), xs(-0.3, 0.25);
  PlanOptions o;
  o.flow = Flow::kFiniteTime;
  o.lambda = 0.8;
  o.samples = 201;
  o.t_final = 4;
  const Trajectory tr = PlanTrajectory(g, kIdentity, x0, xs, o);
  const Eigen::Vector2d z0 = ShearZ(x0), zs = ShearZ(xs);
  const double T = (z0 - zs).norm() / o.lambda;
  ASSERT_TRUE(tr.finite_time_arrival.has_value());
  EXPECT_DOUBLE_EQ(*tr.finite_time_arrival, T);
  ASSERT_LT(T, o.t_final);
  for (int k = 0; k < o.samples; ++k) {
    const double t = tr.t(k);
    // Unit speed lambda in z: |z(t) - z*| = |z0 - z*| - lambda t until T, then 0.
    const double d = (ShearZ(tr.x_world.col(k)) - zs).norm();
    EXPECT_NEAR(d, std::max(0.0, (z0 - zs).norm() - o.lambda * t), 1e-13) << t;
    if (t >= T) {
      EXPECT_LE((tr.x_world.col(k) - xs).norm(), 1e-14) << t;
    }
    if (t < T) {
      // lambda / sigma_max(G) <= |f| <= lambda / sigma_min(G), pointwise.
      const Eigen::Vector2d s = g.Jacobian(tr.x_world.col(k)).jacobiSvd().singularValues();
      const double v = tr.velocity_world.col(k).norm();
      EXPECT_GE(v, o.lambda / s(0) * (1 - 1e-12));
      EXPECT_LE(v, o.lambda / s(1) * (1 + 1e-12));
    } else {
      EXPECT_EQ(tr.velocity_world.col(k).norm(), 0.0) << t;
    }
  }
  ASSERT_TRUE(tr.arrival_time.has_value());
  EXPECT_LE(*tr.arrival_time, T);
  // Closed loop: the integration reaches the goal (|g(x) - z*| <= 1e-8) at T.
  ClosedLoopOptions co;
  co.flow = Flow::kFiniteTime;
  co.lambda = o.lambda;
  const ClosedLoopTrajectory cl = IntegrateClosedLoop(g, kIdentity, x0, FixedGoal(xs), tr.t, co);
  ASSERT_TRUE(cl.stop_time.has_value());
  EXPECT_NEAR(*cl.stop_time, T, 1e-6);
  EXPECT_LE((cl.x_world.col(o.samples - 1) - xs).norm(), 1e-7);
}

TEST(FiniteTimeTest, ClosedLoopArrivalOnAReluModel) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const Eigen::Vector2d x0(0.2, 0.8), xs(0.75, 0.3);
  const double T = (net->Evaluate(Eigen::VectorXd(x0)) - net->Evaluate(Eigen::VectorXd(xs))).norm();
  PlanOptions o;
  o.flow = Flow::kFiniteTime;
  o.t_final = 1.5 * T;
  const Trajectory tr = PlanTrajectory(*net, kIdentity, x0, xs, o);
  EXPECT_NEAR(*tr.finite_time_arrival, T, 1e-15 * T);
  EXPECT_LE(tr.final_error, 1e-12);
  ClosedLoopOptions co;
  co.flow = Flow::kFiniteTime;
  const ClosedLoopTrajectory cl = IntegrateClosedLoop(*net, kIdentity, x0, FixedGoal(xs), tr.t, co);
  ASSERT_TRUE(cl.stop_time.has_value());
  EXPECT_NEAR(*cl.stop_time, T, 1e-6 * std::max(1.0, T));
}

TEST(MovingGoalTest, TracksAGoalOnAStraightZLineWithTheClosedFormLag) {
  // x*(t) = g^{-1}(a + v t): z* moves at constant velocity v, so
  // e_z(t) = z(t) - z*(t) = (e_z(0) + v / lambda) e^{-lambda t} - v / lambda.
  const ShearMap g;
  const Eigen::Vector2d a(-0.4, 0.1), v(0.15, 0.05), x0(0.5, 0.4);
  const double lambda = 2.0, dt = 1e-3, horizon = 4.0;
  GoalPath path;
  const int M = static_cast<int>(horizon / dt) + 1;
  path.t.resize(M);
  path.x_world.resize(2, M);
  for (int i = 0; i < M; ++i) {
    path.t(i) = i * dt;
    path.x_world.col(i) = ShearX(a + v * path.t(i));
  }
  path.source = "test";
  EXPECT_NEAR(path.SpeedBound(), 0.2, 0.1);
  PlanOptions o;
  o.lambda = lambda;
  o.t_final = horizon;
  o.samples = 81;
  const MovingGoalTrajectory m = PlanMovingGoal(g, kIdentity, x0, path, o);
  const Eigen::Vector2d ez0 = ShearZ(x0) - a;
  for (int k = 0; k < o.samples; ++k) {
    const double t = m.trajectory.t(k);
    const Eigen::Vector2d ez = (ez0 + v / lambda) * std::exp(-lambda * t) - v / lambda;
    // The piecewise-linear goal path is within O(dt^2) of the curve.
    EXPECT_LE((m.trajectory.z.col(k) - (a + v * t) - ez).norm(), 1e-6) << t;
    EXPECT_NEAR(m.tracking_error(k), (m.trajectory.x_world.col(k) - ShearX(a + v * t)).norm(), 1e-6);
  }
  // Closed loop in x-space with the moving goal agrees with the z-space integration.
  ClosedLoopOptions co;
  co.lambda = lambda;
  const ClosedLoopTrajectory cl = IntegrateClosedLoop(g, kIdentity, x0, path, m.trajectory.t, co);
  EXPECT_LE((cl.x_world - m.trajectory.x_world).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(GoalPathTest, ParsesAndRejectsBadSamples) {
  const GoalPath p = ParseGoalPath("t,x,y\n0,1,2\n0.5,1,3\n2,1,3\n", "p.csv");
  EXPECT_EQ(p.t.size(), 3);
  EXPECT_DOUBLE_EQ(p.SpeedBound(), 2.0);
  EXPECT_EQ(p.At(0.25), Eigen::Vector2d(1, 2.5));
  EXPECT_EQ(p.At(10), Eigen::Vector2d(1, 3));
  auto expect_error = [](const std::string& text, const std::string& part) {
    try {
      ParseGoalPath(text, "p.csv");
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError);
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  expect_error("0,1,2\n0,1,3\n", "p.csv: sample 1: times must increase");
  expect_error("0.5,1,2\n1,1,3\n", "p.csv: sample 0: the goal path must start at t = 0");
  expect_error("0,1\n", "p.csv: line 1: expected 3 columns");
  expect_error("0,1,2\n1,x,3\n", "p.csv: line 2");
}

TEST(PlanOptionsTest, IsValidNamesTheField) {
  PlanOptions o;
  o.samples = 1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("samples"), std::string::npos) << why;
  EXPECT_DC_ERROR(ThrowUnlessValid(o), ExitCode::kUsage, "samples");
  o = PlanOptions{};
  o.flow = Flow::kGradient;
  EXPECT_THROW(ThrowUnlessValid(o), InvalidOptions);
  EXPECT_EQ(ParseFlow("finite-time"), Flow::kFiniteTime);
  EXPECT_THROW(ParseFlow("fast"), Error);
}

}  // namespace
}  // namespace diffeocert
