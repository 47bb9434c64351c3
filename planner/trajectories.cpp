#include <diffeocert/planner/trajectories.h>

#include <Eigen/Dense>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>

#include <diffeocert/planner/pair_blocks.h>
#include <diffeocert/planner/speed_limit.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/points_io.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert {

namespace {

// zdot of the flow at z for the goal z* (model/z units per second).
Eigen::Vector2d ZVelocity(Flow flow, const Eigen::Vector2d& z, const Eigen::Vector2d& z_goal, double lambda) {
  const Eigen::Vector2d d = z_goal - z;
  if (flow == Flow::kFiniteTime) {
    const double n = d.norm();
    return n > 0 ? Eigen::Vector2d(lambda * d / n) : Eigen::Vector2d::Zero();
  }
  return lambda * d;
}

// Pairs per work item at most: enough points per batched inverse for
// efficient matrix products, small enough to balance the blocks over the
// threads (64, 128 and 256 measured within 5% of each other on the shipped
// model). PairBlockSize makes smaller blocks for fewer pairs, so that even a
// small plan has enough blocks to split (kMinPairBlocks).
constexpr Eigen::Index kPairBlock = 128;
constexpr Eigen::Index kMinPairBlocks = 32;

}  // namespace

const char* FlowName(Flow flow) {
  switch (flow) {
    case Flow::kNaturalGradient:
      return "natural-gradient";
    case Flow::kFiniteTime:
      return "finite-time";
    case Flow::kGradient:
      return "gradient";
  }
  return "?";
}

Flow ParseFlow(const std::string& name) {
  if (name == "natural-gradient") return Flow::kNaturalGradient;
  if (name == "finite-time") return Flow::kFiniteTime;
  if (name == "gradient") return Flow::kGradient;
  ThrowUsageError("flow \"" + name + "\": expected natural-gradient, finite-time or gradient");
}

bool PlanOptions::IsValid(std::string* error) const {
  if (!(lambda > 0) || !std::isfinite(lambda))
    return Invalid(error, "plan: lambda must be a positive number, got " + FormatNumber(lambda));
  if (!(t_final > 0) || !std::isfinite(t_final))
    return Invalid(error, "plan: t_final must be a positive number, got " + FormatNumber(t_final));
  if (samples < 2) return Invalid(error, "plan: samples must be >= 2, got " + std::to_string(samples));
  if (!(arrival_tolerance > 0))
    return Invalid(error, "plan: arrival_tolerance must be > 0, got " + FormatNumber(arrival_tolerance));
  if (arrival_bisections < 0 || arrival_bisections > 60)
    return Invalid(error, "plan: arrival_bisections must be in [0, 60]");
  if (!(path_chord_relative > 0)) return Invalid(error, "plan: path_chord_relative must be > 0");
  if (path_refinement_rounds < 0 || path_refinement_rounds > 30)
    return Invalid(error, "plan: path_refinement_rounds must be in [0, 30]");
  if (inverse.warm_start_iterations < 1) return Invalid(error, "plan: inverse.warm_start_iterations must be >= 1");
  if (flow == Flow::kGradient)
    return Invalid(error,
                   "plan: the gradient flow has no closed form; integrate it in closed loop (IntegrateClosedLoop)");
  return true;
}

bool IntegrationOptions::IsValid(std::string* error) const {
  if (!(absolute_tolerance > 0) || !(relative_tolerance >= 0))
    return Invalid(error, "integration: absolute_tolerance must be > 0 and relative_tolerance >= 0");
  if (!(initial_step > 0)) return Invalid(error, "integration: initial_step must be > 0");
  if (max_steps < 1) return Invalid(error, "integration: max_steps must be >= 1");
  return true;
}

bool ClosedLoopOptions::IsValid(std::string* error) const {
  if (!(lambda > 0) || !std::isfinite(lambda)) return Invalid(error, "closed loop: lambda must be a positive number");
  if (!(stop_distance > 0)) return Invalid(error, "closed loop: stop_distance must be > 0");
  if (!(speed_limit >= 0) || !std::isfinite(speed_limit))
    return Invalid(error, "closed loop: speed_limit must be 0 (none) or a finite number > 0");
  if (!integration.IsValid(error)) return false;
  return true;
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

// A piece of a trajectory between two times, with its end points (model) and
// the Jacobians there.
struct Chord {
  Eigen::Index pair;
  int step;  // the samples' interval [t_step, t_step+1] the piece lies in
  double ta, tb;
  Eigen::Vector2d xa, xb;
  Eigen::Matrix2d Ja, Jb;
};

// Path length and largest speed over the whole path, not only the samples.
//
// The z-path between two samples is a straight segment z(u) = za + u (zb - za).
// On a piecewise-affine g (relu) g^{-1} is affine on each linear region, and
// regions are convex, so the x-path is a polyline whose corners are where it
// changes region: equal Jacobians at both ends mean one region and an exact
// straight piece; otherwise, if it crosses one boundary, the corner is where
// the lines x_a + u Ja^{-1} dz and x_b - (1 - u) Jb^{-1} dz meet, confirmed by
// one evaluation of g there; anything else is bisected in time (batched warm
// inverses) until resolved, up to path_refinement_rounds rounds. On smooth maps
// pieces are bisected until shorter than path_chord_relative times the
// samples' polyline. The speed along a straight
// piece is largest at its start (|G^{-1} zdot| with zdot shrinking along the
// natural flow's segment, constant along the finite-time one), so the largest
// speed is taken over the samples and the corners from both sides.
template <typename Invert>
void RefinePaths(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
                 const Eigen::Matrix2Xd& X, const Eigen::MatrixXd& J, const Eigen::Matrix2Xd& z0,
                 const Eigen::Matrix2Xd& zg, Trajectory* out, Invert& invert) {
  const Eigen::Index B = z0.cols();
  const int N = static_cast<int>(times.size());
  const bool affine = g.is_piecewise_affine();
  std::vector<double> limit(B), length(B, 0.0);
  std::vector<int64_t> points(B, 1);
  std::vector<std::vector<std::pair<double, Eigen::Vector2d>>> path(o.keep_refined_path ? B : 0);
  auto world = [&](const Eigen::Vector2d& v) { return v.cwiseQuotient(n.scale).norm(); };
  auto zat = [&](Eigen::Index b, double t) { return FlowZ(o.flow, z0.col(b), zg.col(b), o.lambda, t); };
  auto speed = [&](Eigen::Index b, const Eigen::Matrix2d& G, const Eigen::Vector2d& z) {
    return world(G.partialPivLu().solve(ZVelocity(o.flow, z, zg.col(b), o.lambda)));
  };
  for (Eigen::Index b = 0; b < B; ++b) out[b].step_length = Eigen::VectorXd::Zero(N);
  auto keep = [&](const Chord& c, const std::optional<std::pair<double, Eigen::Vector2d>>& corner) {
    const double piece = corner ? world(corner->second - c.xa) + world(c.xb - corner->second) : world(c.xb - c.xa);
    length[c.pair] += piece;
    points[c.pair] += corner ? 2 : 1;
    out[c.pair].step_length(c.step + 1) += piece;
    if (o.keep_refined_path) {
      path[c.pair].push_back({c.ta, c.xa});
      if (corner) path[c.pair].push_back(*corner);
    }
  };
  auto jacobian = [&](Eigen::Index col) {
    return Eigen::Matrix2d(Eigen::Map<const Eigen::Matrix2d>(J.col(col).data()));
  };
  std::vector<Chord> open;
  open.reserve(static_cast<size_t>(B) * N);
  for (Eigen::Index b = 0; b < B; ++b) {
    limit[b] = o.path_chord_relative * out[b].path_length;
    for (int k = 0; k + 1 < N; ++k) {
      const Eigen::Index ca = static_cast<Eigen::Index>(k) * B + b, cb = ca + B;
      open.push_back({b, k, times(k), times(k + 1), X.col(ca), X.col(cb), jacobian(ca), jacobian(cb)});
    }
  }
  for (int round = 0; !open.empty(); ++round) {
    const bool last = round >= o.path_refinement_rounds;
    // 1. Exact straight pieces; corner candidates of one-crossing pieces.
    std::vector<Chord> candidates, split;
    std::vector<double> corner_u;
    // A piece not resolved exactly: on a relu map it crosses several regions,
    // and a short chord can still hide a detour and the fastest point (the
    // chord criterion alone left 5% of a shipped-model path uncounted), so it is
    // bisected until resolved; on a smooth map until it is short.
    auto settle_or_split = [&](const Chord& c) {
      if (last || (!affine && world(c.xb - c.xa) <= limit[c.pair]))
        keep(c, std::nullopt);
      else
        split.push_back(c);
    };
    for (const Chord& c : open) {
      if (world(c.xb - c.xa) == 0) {
        keep(c, std::nullopt);
        continue;
      }
      if (affine) {
        const double scale = std::max(c.Ja.cwiseAbs().maxCoeff(), c.Jb.cwiseAbs().maxCoeff());
        if ((c.Ja - c.Jb).cwiseAbs().maxCoeff() <= 1e-12 * scale) {
          keep(c, std::nullopt);
          continue;
        }
        const Eigen::Vector2d dz = zat(c.pair, c.tb) - zat(c.pair, c.ta);
        const Eigen::Vector2d da = c.Ja.partialPivLu().solve(dz), db = c.Jb.partialPivLu().solve(dz);
        const Eigen::Vector2d dd = da - db;
        if (dd.squaredNorm() > 0) {
          const double u = (c.xb - db - c.xa).dot(dd) / dd.squaredNorm();
          if (u > 0 && u < 1) {
            candidates.push_back(c);
            corner_u.push_back(u);
            continue;
          }
        }
      }
      settle_or_split(c);
    }
    // 2. Confirm the corners: g at the corner must be the z-path's point there.
    if (!candidates.empty()) {
      const Eigen::Index C = static_cast<Eigen::Index>(candidates.size());
      PointBatch xc(2, C), gc;
      Eigen::Matrix2Xd zc(2, C);
      for (Eigen::Index i = 0; i < C; ++i) {
        const Chord& c = candidates[i];
        const Eigen::Vector2d za = zat(c.pair, c.ta), zb = zat(c.pair, c.tb);
        zc.col(i) = za + corner_u[i] * (zb - za);
        xc.col(i) = c.xa + corner_u[i] * c.Ja.partialPivLu().solve(zb - za);
      }
      g.Evaluate(xc, &gc);
      for (Eigen::Index i = 0; i < C; ++i) {
        const Chord& c = candidates[i];
        const Eigen::Vector2d xb_line =
            c.xb - (1 - corner_u[i]) * c.Jb.partialPivLu().solve(zat(c.pair, c.tb) - zat(c.pair, c.ta));
        const double tol = 1e-9 * std::max(1.0, zc.col(i).norm());
        if ((gc.col(i) - zc.col(i)).norm() <= tol &&
            world(xb_line - xc.col(i)) <= 1e-9 * std::max(1.0, world(c.xb - c.xa))) {
          keep(c, std::make_pair(c.ta + corner_u[i] * (c.tb - c.ta), Eigen::Vector2d(xc.col(i))));
          Trajectory& tr = out[c.pair];
          // The speed jumps at the corner; the piece after it starts there.
          tr.max_speed = std::max(tr.max_speed, speed(c.pair, c.Jb, zc.col(i)));
        } else {
          settle_or_split(c);
        }
      }
    }
    if (split.empty()) break;
    // 3. Bisect in time: one batched warm inverse, one batched Jacobian.
    const Eigen::Index A = static_cast<Eigen::Index>(split.size());
    Eigen::Matrix2Xd zm(2, A), guess(2, A), xm;
    for (Eigen::Index a = 0; a < A; ++a) {
      zm.col(a) = zat(split[a].pair, 0.5 * (split[a].ta + split[a].tb));
      guess.col(a) = split[a].xa;
    }
    invert(zm, guess, &xm, nullptr);
    PointBatch ym;
    Eigen::MatrixXd Jm;
    g.EvaluateWithJacobian(xm, &ym, &Jm);
    std::vector<Chord> next;
    next.reserve(2 * split.size());
    for (Eigen::Index a = 0; a < A; ++a) {
      const Chord& c = split[a];
      const double tm = 0.5 * (c.ta + c.tb);
      const Eigen::Matrix2d Gm = Eigen::Map<const Eigen::Matrix2d>(Jm.col(a).data());
      Trajectory& tr = out[c.pair];
      tr.max_speed = std::max(tr.max_speed, speed(c.pair, Gm, ym.col(a)));
      next.push_back({c.pair, c.step, c.ta, tm, c.xa, xm.col(a), c.Ja, Gm});
      next.push_back({c.pair, c.step, tm, c.tb, xm.col(a), c.xb, Gm, c.Jb});
    }
    open.swap(next);
  }
  for (Eigen::Index b = 0; b < B; ++b) {
    Trajectory& tr = out[b];
    tr.path_length = length[b];
    tr.path_points = points[b];
    if (o.keep_refined_path) {
      auto& p = path[b];
      std::sort(p.begin(), p.end(), [](const auto& u, const auto& v) { return u.first < v.first; });
      tr.path_world.resize(2, static_cast<Eigen::Index>(p.size()) + 1);
      for (size_t i = 0; i < p.size(); ++i)
        tr.path_world.col(static_cast<Eigen::Index>(i)) = n.ToWorld(Eigen::VectorXd(p[i].second));
      tr.path_world.col(static_cast<Eigen::Index>(p.size())) = tr.x_world.col(N - 1);
    }
  }
}

// Straight z-lines: the flow's z(t) from g(start) to g(goal) (FlowZ), its
// velocity at the sample's g(x(t_k)), corners found exactly between samples.
class StraightZPaths final : public planner::BlockZPaths {
 public:
  StraightZPaths(const PlanOptions& o, Eigen::Matrix2Xd z0, Eigen::Matrix2Xd zg)
      : o_(o), z0_(std::move(z0)), zg_(std::move(zg)) {}
  void Samples(int k, double t, Eigen::Ref<Eigen::Matrix2Xd> z) override {
    if (k == 0) {
      z = z0_;
      return;
    }
    for (Eigen::Index b = 0; b < z0_.cols(); ++b) z.col(b) = At(b, t);
  }
  Eigen::Vector2d At(Eigen::Index b, double t) const override {
    return FlowZ(o_.flow, z0_.col(b), zg_.col(b), o_.lambda, t);
  }
  Eigen::Vector2d SampleVelocity(Eigen::Index b, int, double t, const Eigen::Vector2d& y) const override {
    // The finite-time flow rests at the goal from T on (f is 0 there, not the
    // direction of the inverse's residual).
    if (o_.flow == Flow::kFiniteTime && t >= Length(b) / o_.lambda) return Eigen::Vector2d::Zero();
    return ZVelocity(o_.flow, y, zg_.col(b), o_.lambda);
  }
  double Length(Eigen::Index b) const override { return (z0_.col(b) - zg_.col(b)).norm(); }
  void Refine(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
              const Eigen::Matrix2Xd& X, const Eigen::MatrixXd& J, Trajectory* out,
              planner::BlockInverse& invert) override {
    RefinePaths(g, n, o, times, X, J, z0_, zg_, out, invert);
  }

 private:
  const PlanOptions& o_;
  const Eigen::Matrix2Xd z0_, zg_;
};

}  // namespace

Eigen::VectorXd SampleTimes(const PlanOptions& o) { return Eigen::VectorXd::LinSpaced(o.samples, 0.0, o.t_final); }

void PlanStats::Add(const PlanStats& other) {
  trajectories += other.trajectories;
  inverses += other.inverses;
  cold_fallbacks += other.cold_fallbacks;
  newton_iterations += other.newton_iterations;
  seconds += other.seconds;
}

double PlanStats::mean_newton_iterations() const {
  return inverses > 0 ? static_cast<double>(newton_iterations) / static_cast<double>(inverses) : 0.0;
}

Eigen::Index PairBlockSize(Eigen::Index pairs) {
  const Eigen::Index per_block = (pairs + kMinPairBlocks - 1) / kMinPairBlocks;
  return std::clamp<Eigen::Index>((per_block + 3) / 4 * 4, 4, kPairBlock);
}

std::vector<Trajectory> PlanPairList(const DiffeoMap& g, const Normalization& n, const Eigen::Matrix2Xd& starts_world,
                                     const Eigen::Matrix2Xd& goals_world, const std::vector<Eigen::Index>& pairs,
                                     const PlanOptions& o, PlanStats* stats_out) {
  ThrowUnlessValid(o);
  DC_THROW_UNLESS(g.dim() == 2 && n.scale.size() == 2);
  const auto clock = std::chrono::steady_clock::now();
  const Eigen::Index G = goals_world.cols();
  const auto blocks = planner::WholeBlocks(pairs, starts_world.cols() * G, "PlanPairList");
  const Eigen::Matrix2Xd xs = n.ToModel(Eigen::MatrixXd(starts_world)), xg = n.ToModel(Eigen::MatrixXd(goals_world));
  PointBatch zs, zg;
  g.Evaluate(xs, &zs);
  g.Evaluate(xg, &zg);
  auto paths_of = [&](size_t first, size_t end) -> std::unique_ptr<planner::BlockZPaths> {
    Eigen::Matrix2Xd bz0, bzg;
    planner::GatherPairEnds(pairs, first, end, zs, zg, &bz0, &bzg);
    return std::make_unique<StraightZPaths>(o, std::move(bz0), std::move(bzg));
  };
  return planner::PlanBlocks(g, n, o, xs, xg, pairs, blocks, paths_of, clock, stats_out);
}

std::vector<Trajectory> PlanPairs(const DiffeoMap& g, const Normalization& n, const Eigen::Matrix2Xd& starts_world,
                                  const Eigen::Matrix2Xd& goals_world, const PlanOptions& o, PlanStats* stats_out) {
  std::vector<Eigen::Index> all(static_cast<size_t>(starts_world.cols() * goals_world.cols()));
  for (size_t p = 0; p < all.size(); ++p) all[p] = static_cast<Eigen::Index>(p);
  return PlanPairList(g, n, starts_world, goals_world, all, o, stats_out);
}

Trajectory PlanTrajectory(const DiffeoMap& g, const Normalization& n, const Eigen::Vector2d& start_world,
                          const Eigen::Vector2d& goal_world, const PlanOptions& options) {
  return PlanPairs(g, n, Eigen::Matrix2Xd(start_world), Eigen::Matrix2Xd(goal_world), options).front();
}

// ---------------------------------------------------------------------------
void GoalPath::Validate() const {
  const std::string where = source.empty() ? std::string("goal path") : source;
  if (t.size() < 1 || x_world.cols() != t.size()) ThrowDataError(where + ": no goal samples");
  if (t(0) != 0.0)
    ThrowDataError(where + ": sample 0: the goal path must start at t = 0, got t = " + FormatNumber(t(0)));
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t(i)) || !x_world.col(i).allFinite())
      ThrowDataError(where + ": sample " + std::to_string(i) + ": non-finite value");
    if (i > 0 && !(t(i) > t(i - 1)))
      ThrowDataError(where + ": sample " + std::to_string(i) + ": times must increase (t = " + FormatNumber(t(i)) +
                     " after " + FormatNumber(t(i - 1)) + ")");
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
  auto stepper =
      odeint::make_dense_output(o.absolute_tolerance, o.relative_tolerance, odeint::runge_kutta_dopri5<State>());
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
      ThrowInternal("closed-loop integration: more than " + std::to_string(o.max_steps) +
                    " steps before t = " + FormatNumber(times(N - 1)) + " (stopped at t = " + FormatNumber(t) + ")");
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
  ThrowUnlessValid(o);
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
    const Eigen::Vector2d f = planner::CapWorldSpeed(
        FlowField(g, n, o.flow, Eigen::Vector2d(x[0], x[1]), z_goal(t), o.lambda).col(0), n.scale, o.speed_limit);
    dxdt = {f.x(), f.y()};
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
  ThrowUnlessValid(o);
  goal.Validate();
  ThrowUnlessValid(integration);
  if (o.flow != Flow::kNaturalGradient) ThrowUsageError("plan: a moving goal needs the natural gradient flow (Thm 2)");
  const Eigen::VectorXd times = Eigen::VectorXd::LinSpaced(o.samples, 0.0, o.t_final);
  const Eigen::Vector2d x0 = n.ToModel(Eigen::VectorXd(start_world));
  const Eigen::Vector2d z0 = g.Evaluate(Eigen::VectorXd(x0));
  auto z_goal = [&](double t) -> Eigen::Vector2d { return g.Evaluate(n.ToModel(Eigen::VectorXd(goal.At(t)))); };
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
    X.col(k) =
        (o.warm_start ? g.InverseFrom(zk, PointBatch(X.col(k - 1)), o.inverse, &s) : g.Inverse(zk, o.inverse, &s))
            .col(0);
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
    tr.max_pushforward_residual =
        std::max(tr.max_pushforward_residual, (G * f - zdot).norm() / std::max(1.0, zdot.norm()));
    tr.max_inverse_residual =
        std::max(tr.max_inverse_residual, (Y.col(k) - tr.z.col(k)).norm() / std::max(1.0, tr.z.col(k).norm()));
    if (k > 0) tr.path_length += (tr.x_world.col(k) - tr.x_world.col(k - 1)).norm();
  }
  tr.final_error = m.tracking_error(N - 1);
  tr.z_distance = (z0 - z_goal(0)).norm();
  return m;
}

}  // namespace diffeocert
