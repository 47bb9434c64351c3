#include "src/planner.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <array>
#include <atomic>
#include <boost/numeric/odeint.hpp>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <sstream>

#include "src/error.h"
#include "src/points_io.h"
#include "src/safetensors.h"

namespace diffeocert {

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// zdot of the flow at z for the goal z* (model/z units per second).
Eigen::Vector2d ZVelocity(Flow flow, const Eigen::Vector2d& z, const Eigen::Vector2d& z_goal, double lambda) {
  const Eigen::Vector2d d = z_goal - z;
  if (flow == Flow::kFiniteTime) {
    const double n = d.norm();
    return n > 0 ? Eigen::Vector2d(lambda * d / n) : Eigen::Vector2d::Zero();
  }
  return lambda * d;
}

// Pairs per work item: enough points per batched inverse for efficient
// matrix products, small enough to balance the blocks over the threads.
constexpr int kPairBlock = 64;

}  // namespace

const char* FlowName(Flow flow) {
  switch (flow) {
    case Flow::kNaturalGradient: return "natural-gradient";
    case Flow::kFiniteTime: return "finite-time";
    case Flow::kGradient: return "gradient";
  }
  return "?";
}

Flow ParseFlow(const std::string& name) {
  if (name == "natural-gradient") return Flow::kNaturalGradient;
  if (name == "finite-time") return Flow::kFiniteTime;
  if (name == "gradient") return Flow::kGradient;
  ThrowUsageError("flow \"" + name + "\": expected natural-gradient, finite-time or gradient");
}

void PlanOptions::Validate() const {
  if (!(lambda > 0) || !std::isfinite(lambda)) ThrowUsageError("plan: lambda must be a positive number, got " + Num(lambda));
  if (!(t_final > 0) || !std::isfinite(t_final)) ThrowUsageError("plan: t_final must be a positive number, got " + Num(t_final));
  if (samples < 2) ThrowUsageError("plan: samples must be >= 2, got " + std::to_string(samples));
  if (!(arrival_tolerance > 0)) ThrowUsageError("plan: arrival_tolerance must be > 0, got " + Num(arrival_tolerance));
  if (arrival_bisections < 0 || arrival_bisections > 60) ThrowUsageError("plan: arrival_bisections must be in [0, 60]");
  if (!(path_chord_relative > 0)) ThrowUsageError("plan: path_chord_relative must be > 0");
  if (path_refinement_rounds < 0 || path_refinement_rounds > 30)
    ThrowUsageError("plan: path_refinement_rounds must be in [0, 30]");
  if (inverse.warm_start_iterations < 1) ThrowUsageError("plan: inverse.warm_start_iterations must be >= 1");
  if (flow == Flow::kGradient)
    ThrowUsageError("plan: the gradient flow has no closed form; integrate it in closed loop (IntegrateClosedLoop)");
}

void IntegrationOptions::Validate() const {
  if (!(absolute_tolerance > 0) || !(relative_tolerance >= 0))
    ThrowUsageError("integration: absolute_tolerance must be > 0 and relative_tolerance >= 0");
  if (!(initial_step > 0)) ThrowUsageError("integration: initial_step must be > 0");
  if (max_steps < 1) ThrowUsageError("integration: max_steps must be >= 1");
}

void ClosedLoopOptions::Validate() const {
  if (!(lambda > 0) || !std::isfinite(lambda)) ThrowUsageError("closed loop: lambda must be a positive number");
  if (!(stop_distance > 0)) ThrowUsageError("closed loop: stop_distance must be > 0");
  integration.Validate();
}

Eigen::Matrix2Xd FlowField(const DiffeoMap& g, const Normalization& n, Flow flow, const Eigen::Matrix2Xd& x_model,
                           const Eigen::Vector2d& z_goal, double lambda) {
  DC_THROW_UNLESS(g.dim() == 2);
  PointBatch y;
  Eigen::MatrixXd J;
  g.EvaluateWithJacobian(x_model, &y, &J);
  Eigen::Matrix2Xd f(2, x_model.cols());
  const Eigen::Vector2d D2 = n.scale.array().square();
  for (Eigen::Index i = 0; i < x_model.cols(); ++i) {
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(i).data());
    if (flow == Flow::kGradient) {
      // V(x_world) = (lambda/2)|g - z*|^2: xdot_world = -lambda D G^T (g - z*), xdot_model = D xdot_world.
      f.col(i) = -lambda * D2.cwiseProduct(G.transpose() * (y.col(i) - z_goal));
    } else {
      f.col(i) = G.partialPivLu().solve(ZVelocity(flow, y.col(i), z_goal, lambda));
    }
  }
  return f;
}

Eigen::Matrix2Xd NaturalGradientField(const DiffeoMap& g, const Eigen::Matrix2Xd& x_model,
                                      const Eigen::Vector2d& z_goal, double lambda) {
  return FlowField(g, Normalization::Identity(2), Flow::kNaturalGradient, x_model, z_goal, lambda);
}

Eigen::Vector2d FlowZ(Flow flow, const Eigen::Vector2d& z0, const Eigen::Vector2d& zs, double lambda, double t) {
  if (flow == Flow::kFiniteTime) {
    const double d = (z0 - zs).norm();
    if (d == 0) return zs;
    const double s = std::max(0.0, 1.0 - lambda * t / d);
    return zs + s * (z0 - zs);
  }
  return zs + std::exp(-lambda * t) * (z0 - zs);
}

namespace {

// A chord of a trajectory's polyline between two times, with its end points (model).
struct Chord {
  Eigen::Index pair;
  double ta, tb;
  Eigen::Vector2d xa, xb;
};

// Bisects long chords in time, all pairs of the block in one batched inverse
// per round; sets path_length, path_points, max_speed (and path_world).
template <typename Invert>
void RefinePaths(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
                 const Eigen::Matrix2Xd& X, const Eigen::Matrix2Xd& z0, const Eigen::Matrix2Xd& zg, Trajectory* out,
                 Invert& invert) {
  const Eigen::Index B = z0.cols();
  const int N = static_cast<int>(times.size());
  std::vector<double> limit(B);
  std::vector<std::vector<Chord>> done(B);
  std::vector<Chord> open;
  auto world_length = [&](const Chord& c) { return (c.xb - c.xa).cwiseQuotient(n.scale).norm(); };
  for (Eigen::Index b = 0; b < B; ++b) {
    limit[b] = o.path_chord_relative * out[b].path_length;
    for (int k = 0; k + 1 < N; ++k) {
      Chord c{b, times(k), times(k + 1), X.col(static_cast<Eigen::Index>(k) * B + b),
              X.col(static_cast<Eigen::Index>(k + 1) * B + b)};
      (world_length(c) > limit[b] ? open : done[b]).push_back(c);
    }
  }
  std::vector<Eigen::Vector2d> extra_x;  // refined points (model), for their speeds
  std::vector<Eigen::Index> extra_pair;
  for (int round = 0; round < o.path_refinement_rounds && !open.empty(); ++round) {
    const Eigen::Index A = static_cast<Eigen::Index>(open.size());
    Eigen::Matrix2Xd zm(2, A), guess(2, A), xm;
    for (Eigen::Index a = 0; a < A; ++a) {
      const Chord& c = open[a];
      zm.col(a) = FlowZ(o.flow, z0.col(c.pair), zg.col(c.pair), o.lambda, 0.5 * (c.ta + c.tb));
      guess.col(a) = c.xa;
    }
    invert(zm, guess, &xm, nullptr);
    std::vector<Chord> next;
    for (Eigen::Index a = 0; a < A; ++a) {
      const Chord& c = open[a];
      const double tm = 0.5 * (c.ta + c.tb);
      extra_x.push_back(xm.col(a));
      extra_pair.push_back(c.pair);
      for (const Chord& half : {Chord{c.pair, c.ta, tm, c.xa, xm.col(a)}, Chord{c.pair, tm, c.tb, xm.col(a), c.xb}})
        (world_length(half) > limit[c.pair] && round + 1 < o.path_refinement_rounds ? next : done[c.pair]).push_back(half);
    }
    open.swap(next);
  }
  for (const Chord& c : open) done[c.pair].push_back(c);
  for (Eigen::Index b = 0; b < B; ++b) {
    Trajectory& tr = out[b];
    std::sort(done[b].begin(), done[b].end(), [](const Chord& p, const Chord& q) { return p.ta < q.ta; });
    tr.path_length = 0;
    for (const Chord& c : done[b]) tr.path_length += world_length(c);
    tr.path_points = static_cast<int64_t>(done[b].size()) + 1;
    if (o.keep_refined_path) {
      tr.path_world.resize(2, tr.path_points);
      for (size_t i = 0; i < done[b].size(); ++i)
        tr.path_world.col(static_cast<Eigen::Index>(i)) = n.ToWorld(Eigen::VectorXd(done[b][i].xa));
      tr.path_world.col(tr.path_points - 1) = tr.x_world.col(N - 1);
    }
  }
  // Speeds at the refined points (one batched Jacobian).
  if (!extra_x.empty()) {
    const Eigen::Index E = static_cast<Eigen::Index>(extra_x.size());
    PointBatch xe(2, E), y;
    for (Eigen::Index e = 0; e < E; ++e) xe.col(e) = extra_x[e];
    Eigen::MatrixXd J;
    g.EvaluateWithJacobian(xe, &y, &J);
    for (Eigen::Index e = 0; e < E; ++e) {
      const Eigen::Map<const Eigen::Matrix2d> G(J.col(e).data());
      const Eigen::Vector2d f = G.partialPivLu().solve(ZVelocity(o.flow, y.col(e), zg.col(extra_pair[e]), o.lambda));
      Trajectory& tr = out[extra_pair[e]];
      tr.max_speed = std::max(tr.max_speed, f.cwiseQuotient(n.scale).norm());
    }
  }
}

// One block of pairs, stepped through the time samples together.
void PlanBlock(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
               const Eigen::Matrix2Xd& x0, const Eigen::Matrix2Xd& xg, const Eigen::Matrix2Xd& z0,
               const Eigen::Matrix2Xd& zg, Trajectory* out, PlanStats* stats, std::mutex* mutex) {
  const Eigen::Index B = x0.cols();
  const int N = static_cast<int>(times.size());
  int64_t inverses = 0, cold = 0;
  double newton = 0;
  // x(t_k) in model coordinates for the whole block: column k * B + b; Y, J:
  // g and G there (the warm-started inverse of sample k + 1 evaluates them).
  const Eigen::Index NB = static_cast<Eigen::Index>(N) * B;
  Eigen::Matrix2Xd X(2, NB), Z(2, NB);
  PointBatch Y(2, NB);
  Eigen::MatrixXd J(4, NB);
  X.leftCols(B) = x0;
  Z.leftCols(B) = z0;
  auto invert = [&](const Eigen::Matrix2Xd& z, const Eigen::Matrix2Xd& guess, Eigen::Matrix2Xd* x,
                    StartEvaluation* at_start) {
    InverseStats s;
    *x = o.warm_start ? g.InverseFrom(z, guess, o.inverse, &s, at_start) : g.Inverse(z, o.inverse, &s);
    inverses += z.cols();
    cold += o.warm_start ? s.cold_fallbacks : z.cols();
    if (o.warm_start) newton += s.mean_newton_iterations * static_cast<double>(z.cols());
  };
  Eigen::Matrix2Xd zk(2, B), xk;
  StartEvaluation at_start;
  for (int k = 1; k < N; ++k) {
    for (Eigen::Index b = 0; b < B; ++b) zk.col(b) = FlowZ(o.flow, z0.col(b), zg.col(b), o.lambda, times(k));
    const Eigen::Index prev = static_cast<Eigen::Index>(k - 1) * B;
    invert(zk, X.middleCols(prev, B), &xk, o.warm_start ? &at_start : nullptr);
    if (o.warm_start) {
      Y.middleCols(prev, B) = at_start.value;
      J.middleCols(prev, B) = at_start.jacobian;
    }
    X.middleCols(static_cast<Eigen::Index>(k) * B, B) = xk;
    Z.middleCols(static_cast<Eigen::Index>(k) * B, B) = zk;
  }
  {
    // g and G at the samples the inverses did not start from.
    const Eigen::Index first = o.warm_start ? NB - B : 0;
    PointBatch y;
    Eigen::MatrixXd j;
    g.EvaluateWithJacobian(X.rightCols(NB - first), &y, &j);
    Y.rightCols(NB - first) = y;
    J.rightCols(NB - first) = j;
  }
  const Eigen::Matrix2Xd Xw = n.ToWorld(Eigen::MatrixXd(X));
  const Eigen::Vector2d inv_scale = n.scale.cwiseInverse();
  for (Eigen::Index b = 0; b < B; ++b) {
    Trajectory& tr = out[b];
    tr.t = times;
    tr.x_world.resize(2, N);
    tr.z.resize(2, N);
    tr.velocity_world.resize(2, N);
    tr.start_world = Xw.col(b);
    tr.goal_world = n.ToWorld(Eigen::VectorXd(xg.col(b)));
    tr.z_distance = (z0.col(b) - zg.col(b)).norm();
    if (o.flow == Flow::kFiniteTime) tr.finite_time_arrival = tr.z_distance / o.lambda;
    for (int k = 0; k < N; ++k) {
      const Eigen::Index c = static_cast<Eigen::Index>(k) * B + b;
      tr.x_world.col(k) = Xw.col(c);
      tr.z.col(k) = Z.col(c);
      const Eigen::Map<const Eigen::Matrix2d> G(J.col(c).data());
      // The finite-time flow rests at the goal from T on (f is 0 there, not the
      // direction of the inverse's residual).
      const bool resting = tr.finite_time_arrival && times(k) >= *tr.finite_time_arrival;
      const Eigen::Vector2d zdot =
          resting ? Eigen::Vector2d::Zero() : ZVelocity(o.flow, Y.col(c), zg.col(b), o.lambda);
      const Eigen::Vector2d f = G.partialPivLu().solve(zdot);
      tr.velocity_world.col(k) = f.cwiseProduct(inv_scale);
      tr.max_pushforward_residual =
          std::max(tr.max_pushforward_residual, (G * f - zdot).norm() / std::max(1.0, zdot.norm()));
      tr.max_inverse_residual =
          std::max(tr.max_inverse_residual, (Y.col(c) - Z.col(c)).norm() / std::max(1.0, Z.col(c).norm()));
      if (k > 0) tr.path_length += (tr.x_world.col(k) - tr.x_world.col(k - 1)).norm();
      tr.max_speed = std::max(tr.max_speed, tr.velocity_world.col(k).norm());
    }
    tr.final_error = (tr.x_world.col(N - 1) - tr.goal_world).norm();
  }
  RefinePaths(g, n, o, times, X, z0, zg, out, invert);
  // Arrival: the last sample outside the tolerance brackets the time; bisect
  // all bracketed pairs of the block together.
  std::vector<Eigen::Index> active;
  std::vector<double> lo, hi;
  for (Eigen::Index b = 0; b < B; ++b) {
    Trajectory& tr = out[b];
    int last_out = -1;
    for (int k = N - 1; k >= 0; --k)
      if ((tr.x_world.col(k) - tr.goal_world).norm() > o.arrival_tolerance) {
        last_out = k;
        break;
      }
    if (last_out == N - 1) continue;  // not arrived by t_final
    if (last_out < 0) {
      tr.arrival_time = 0.0;
      continue;
    }
    active.push_back(b);
    lo.push_back(times(last_out));
    hi.push_back(times(last_out + 1));
  }
  if (!active.empty()) {
    const Eigen::Index A = static_cast<Eigen::Index>(active.size());
    Eigen::Matrix2Xd guess(2, A), zm(2, A), xm;
    for (Eigen::Index a = 0; a < A; ++a) {
      const int k = static_cast<int>(std::lround(lo[a] / (times(1) - times(0))));
      guess.col(a) = X.col(static_cast<Eigen::Index>(std::clamp(k, 0, N - 1)) * B + active[a]);
    }
    for (int it = 0; it < o.arrival_bisections; ++it) {
      for (Eigen::Index a = 0; a < A; ++a) {
        const Eigen::Index b = active[a];
        zm.col(a) = FlowZ(o.flow, z0.col(b), zg.col(b), o.lambda, 0.5 * (lo[a] + hi[a]));
      }
      invert(zm, guess, &xm, nullptr);
      const Eigen::Matrix2Xd xw = n.ToWorld(Eigen::MatrixXd(xm));
      for (Eigen::Index a = 0; a < A; ++a) {
        const double mid = 0.5 * (lo[a] + hi[a]);
        if ((xw.col(a) - out[active[a]].goal_world).norm() > o.arrival_tolerance) {
          lo[a] = mid;
          guess.col(a) = xm.col(a);
        } else {
          hi[a] = mid;
        }
      }
    }
    for (Eigen::Index a = 0; a < A; ++a) out[active[a]].arrival_time = hi[a];
  }
  std::lock_guard<std::mutex> lock(*mutex);
  stats->inverses += inverses;
  stats->cold_fallbacks += cold;
  stats->mean_newton_iterations += newton;  // summed; normalised by the caller
  stats->trajectories += B;
}

}  // namespace

std::vector<Trajectory> PlanPairs(const DiffeoMap& g, const Normalization& n, const Eigen::Matrix2Xd& starts_world,
                                  const Eigen::Matrix2Xd& goals_world, const PlanOptions& o, PlanStats* stats_out) {
  o.Validate();
  DC_THROW_UNLESS(g.dim() == 2 && n.scale.size() == 2);
  const auto start = std::chrono::steady_clock::now();
  const Eigen::Index S = starts_world.cols(), G = goals_world.cols(), P = S * G;
  const Eigen::Matrix2Xd xs = n.ToModel(Eigen::MatrixXd(starts_world)), xg = n.ToModel(Eigen::MatrixXd(goals_world));
  PointBatch zs, zg;
  g.Evaluate(xs, &zs);
  g.Evaluate(xg, &zg);
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(o.samples, 0.0, o.t_final);
  std::vector<Trajectory> out(static_cast<size_t>(P));
  PlanStats stats;
  std::mutex mutex;
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, P, kPairBlock), [&](const auto& r) {
    const Eigen::Index B = static_cast<Eigen::Index>(r.size());
    Eigen::Matrix2Xd bx0(2, B), bxg(2, B), bz0(2, B), bzg(2, B);
    for (Eigen::Index b = 0; b < B; ++b) {
      const Eigen::Index p = r.begin() + b, i = p / G, j = p % G;
      bx0.col(b) = xs.col(i);
      bxg.col(b) = xg.col(j);
      bz0.col(b) = zs.col(i);
      bzg.col(b) = zg.col(j);
    }
    PlanBlock(g, n, o, times, bx0, bxg, bz0, bzg, out.data() + r.begin(), &stats, &mutex);
  });
  if (stats.inverses > 0 && o.warm_start) stats.mean_newton_iterations /= static_cast<double>(stats.inverses);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats_out) *stats_out = stats;
  return out;
}

Trajectory PlanTrajectory(const DiffeoMap& g, const Normalization& n, const Eigen::Vector2d& start_world,
                          const Eigen::Vector2d& goal_world, const PlanOptions& options) {
  return PlanPairs(g, n, Eigen::Matrix2Xd(start_world), Eigen::Matrix2Xd(goal_world), options).front();
}

// ---------------------------------------------------------------------------
void GoalPath::Validate() const {
  const std::string where = source.empty() ? std::string("goal path") : source;
  if (t.size() < 1 || x_world.cols() != t.size()) ThrowDataError(where + ": no goal samples");
  if (t(0) != 0.0) ThrowDataError(where + ": sample 0: the goal path must start at t = 0, got t = " + Num(t(0)));
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t(i)) || !x_world.col(i).allFinite())
      ThrowDataError(where + ": sample " + std::to_string(i) + ": non-finite value");
    if (i > 0 && !(t(i) > t(i - 1)))
      ThrowDataError(where + ": sample " + std::to_string(i) + ": times must increase (t = " + Num(t(i)) +
                     " after " + Num(t(i - 1)) + ")");
  }
}

Eigen::Vector2d GoalPath::At(double time) const {
  const Eigen::Index n = t.size();
  if (time <= t(0)) return x_world.col(0);
  if (time >= t(n - 1)) return x_world.col(n - 1);
  const Eigen::Index i = std::upper_bound(t.data(), t.data() + n, time) - t.data() - 1;
  const double s = (time - t(i)) / (t(i + 1) - t(i));
  return (1 - s) * x_world.col(i) + s * x_world.col(i + 1);
}

double GoalPath::SpeedBound() const {
  double b = 0;
  for (Eigen::Index i = 0; i + 1 < t.size(); ++i)
    b = std::max(b, (x_world.col(i + 1) - x_world.col(i)).norm() / (t(i + 1) - t(i)));
  return b;
}

GoalPath ParseGoalPath(const std::string& text, const std::string& source) {
  const PointBatch rows = ParsePoints(text, source, 3);
  GoalPath p;
  p.t = rows.row(0).transpose();
  p.x_world = rows.bottomRows(2);
  p.source = source;
  p.Validate();
  return p;
}

GoalPath ReadGoalPath(const std::string& path) { return ParseGoalPath(ReadFileToString(path), path); }

GoalPath FixedGoal(const Eigen::Vector2d& goal_world) {
  GoalPath p;
  p.t = Eigen::VectorXd::Zero(1);
  p.x_world = goal_world;
  p.source = "fixed goal";
  return p;
}

// ---------------------------------------------------------------------------
namespace {

namespace odeint = boost::numeric::odeint;
using State = std::array<double, 2>;

// Dormand-Prince 5(4) with error control and dense output (Boost.Odeint),
// observed at `times`; the step never crosses a breakpoint (where the
// right-hand side is not smooth in t), and restarts there. `stop` ends the
// integration early (the state is then held). Returns accepted steps.
struct DopriRun {
  Eigen::Matrix2Xd states;
  int64_t steps = 0;
  std::optional<double> stop_time;
};

DopriRun IntegrateDopri(const std::function<void(const State&, State&, double)>& rhs, const State& x0,
                        const Eigen::VectorXd& times, const std::vector<double>& breakpoints,
                        const IntegrationOptions& o, const std::function<bool(const State&, double)>& stop) {
  DopriRun run;
  const Eigen::Index N = times.size();
  run.states.resize(2, N);
  auto stepper = odeint::make_dense_output(o.absolute_tolerance, o.relative_tolerance, odeint::runge_kutta_dopri5<State>());
  auto system = [&](const State& x, State& dxdt, double t) { rhs(x, dxdt, t); };
  double t = times(0);
  State x = x0;
  Eigen::Index next = 0;
  size_t bp = 0;
  while (bp < breakpoints.size() && breakpoints[bp] <= t) ++bp;
  double dt = o.initial_step;
  stepper.initialize(x, t, dt);
  auto record = [&](Eigen::Index k, const State& s) { run.states.col(k) = Eigen::Vector2d(s[0], s[1]); };
  while (next < N && times(next) <= t) record(next++, x);
  while (next < N) {
    if (++run.steps > o.max_steps)
      ThrowInternal("closed-loop integration: more than " + std::to_string(o.max_steps) + " steps before t = " +
                    Num(times(N - 1)) + " (stopped at t = " + Num(t) + ")");
    // Land exactly on the next breakpoint instead of stepping across it.
    const double limit = bp < breakpoints.size() ? breakpoints[bp] : times(N - 1);
    if (stepper.current_time() + stepper.current_time_step() > limit)
      stepper.initialize(stepper.current_state(), stepper.current_time(), limit - stepper.current_time());
    const auto interval = stepper.do_step(system);
    State s;
    while (next < N && times(next) <= interval.second) {
      stepper.calc_state(times(next), s);
      record(next++, s);
    }
    t = interval.second;
    x = stepper.current_state();
    if (stop && stop(x, t)) {
      run.stop_time = t;
      while (next < N) record(next++, x);
      break;
    }
    if (bp < breakpoints.size() && t >= breakpoints[bp]) {
      while (bp < breakpoints.size() && breakpoints[bp] <= t) ++bp;
      stepper.initialize(x, t, stepper.current_time_step());  // restart: the derivative jumps here
    }
  }
  return run;
}

std::vector<double> Breakpoints(const GoalPath& goal) {
  return std::vector<double>(goal.t.data() + 1, goal.t.data() + goal.t.size());
}

}  // namespace

ClosedLoopTrajectory IntegrateClosedLoop(const DiffeoMap& g, const Normalization& n, const Eigen::Vector2d& start_world,
                                         const GoalPath& goal, const Eigen::VectorXd& times,
                                         const ClosedLoopOptions& o) {
  o.Validate();
  goal.Validate();
  DC_THROW_UNLESS(g.dim() == 2 && times.size() >= 1 && times(0) == 0.0);
  for (Eigen::Index k = 1; k < times.size(); ++k) DC_THROW_UNLESS(times(k) > times(k - 1));
  ClosedLoopTrajectory out;
  const bool fixed = goal.t.size() == 1;
  const Eigen::Vector2d z_fixed = g.Evaluate(n.ToModel(Eigen::VectorXd(goal.x_world.col(0))));
  auto z_goal = [&](double t) -> Eigen::Vector2d {
    return fixed ? z_fixed : Eigen::Vector2d(g.Evaluate(n.ToModel(Eigen::VectorXd(goal.At(t)))));
  };
  int64_t evaluations = 0;
  auto rhs = [&](const State& x, State& dxdt, double t) {
    ++evaluations;
    const Eigen::Matrix2Xd f = FlowField(g, n, o.flow, Eigen::Vector2d(x[0], x[1]), z_goal(t), o.lambda);
    dxdt = {f(0, 0), f(1, 0)};
  };
  std::function<bool(const State&, double)> stop;
  if (o.flow == Flow::kFiniteTime)
    stop = [&](const State& x, double t) {
      return (g.Evaluate(Eigen::VectorXd(Eigen::Vector2d(x[0], x[1]))) - z_goal(t)).norm() <= o.stop_distance;
    };
  const Eigen::Vector2d x0 = n.ToModel(Eigen::VectorXd(start_world));
  const DopriRun run = IntegrateDopri(rhs, State{x0.x(), x0.y()}, times, Breakpoints(goal), o.integration, stop);
  out.t = times;
  out.x_world = n.ToWorld(Eigen::MatrixXd(run.states));
  out.steps = run.steps;
  out.field_evaluations = evaluations;
  out.stop_time = run.stop_time;
  return out;
}

MovingGoalTrajectory PlanMovingGoal(const DiffeoMap& g, const Normalization& n, const Eigen::Vector2d& start_world,
                                    const GoalPath& goal, const PlanOptions& o, const IntegrationOptions& integration) {
  o.Validate();
  goal.Validate();
  integration.Validate();
  if (o.flow != Flow::kNaturalGradient) ThrowUsageError("plan: a moving goal needs the natural gradient flow (Thm 2)");
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(o.samples, 0.0, o.t_final);
  const Eigen::Vector2d x0 = n.ToModel(Eigen::VectorXd(start_world));
  const Eigen::Vector2d z0 = g.Evaluate(Eigen::VectorXd(x0));
  auto z_goal = [&](double t) -> Eigen::Vector2d {
    return g.Evaluate(n.ToModel(Eigen::VectorXd(goal.At(t))));
  };
  // zdot = lambda (g(x*(t)) - z): smooth between the goal samples.
  auto rhs = [&](const State& z, State& dzdt, double t) {
    const Eigen::Vector2d d = o.lambda * (z_goal(t) - Eigen::Vector2d(z[0], z[1]));
    dzdt = {d.x(), d.y()};
  };
  const DopriRun run = IntegrateDopri(rhs, State{z0.x(), z0.y()}, times, Breakpoints(goal), integration, nullptr);
  MovingGoalTrajectory m;
  m.integration_steps = run.steps;
  Trajectory& tr = m.trajectory;
  const int N = o.samples;
  tr.t = times;
  tr.z = run.states;
  tr.start_world = start_world;
  tr.goal_world = goal.At(o.t_final);
  // Pull back sample by sample, each inverse warm-started from the previous one.
  Eigen::Matrix2Xd X(2, N);
  X.col(0) = x0;
  for (int k = 1; k < N; ++k) {
    InverseStats s;
    const PointBatch zk = tr.z.col(k);
    X.col(k) = (o.warm_start ? g.InverseFrom(zk, PointBatch(X.col(k - 1)), o.inverse, &s) : g.Inverse(zk, o.inverse, &s)).col(0);
  }
  tr.x_world = n.ToWorld(Eigen::MatrixXd(X));
  m.goal_world.resize(2, N);
  m.tracking_error.resize(N);
  tr.velocity_world.resize(2, N);
  PointBatch Y;
  Eigen::MatrixXd J;
  g.EvaluateWithJacobian(X, &Y, &J);
  for (int k = 0; k < N; ++k) {
    m.goal_world.col(k) = goal.At(times(k));
    m.tracking_error(k) = (tr.x_world.col(k) - m.goal_world.col(k)).norm();
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(k).data());
    const Eigen::Vector2d zdot = o.lambda * (z_goal(times(k)) - Y.col(k));
    const Eigen::Vector2d f = G.partialPivLu().solve(zdot);
    tr.velocity_world.col(k) = f.cwiseQuotient(n.scale);
    tr.max_speed = std::max(tr.max_speed, tr.velocity_world.col(k).norm());
    tr.max_pushforward_residual = std::max(tr.max_pushforward_residual, (G * f - zdot).norm() / std::max(1.0, zdot.norm()));
    tr.max_inverse_residual = std::max(tr.max_inverse_residual, (Y.col(k) - tr.z.col(k)).norm() / std::max(1.0, tr.z.col(k).norm()));
    if (k > 0) tr.path_length += (tr.x_world.col(k) - tr.x_world.col(k - 1)).norm();
  }
  tr.final_error = m.tracking_error(N - 1);
  tr.z_distance = (z0 - z_goal(0)).norm();
  return m;
}

}  // namespace diffeocert
