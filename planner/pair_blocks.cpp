#include <diffeocert/planner/pair_blocks.h>

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert::planner {

void BlockInverse::operator()(const Eigen::Matrix2Xd& z, const Eigen::Matrix2Xd& guess, Eigen::Matrix2Xd* x,
                              StartEvaluation* at_start) {
  const PlanOptions& o = options_;
  InverseStats s;
  *x = o.warm_start ? g_.InverseFrom(z, guess, o.inverse, &s, at_start) : g_.Inverse(z, o.inverse, &s);
  inverses += z.cols();
  cold_fallbacks += o.warm_start ? s.cold_fallbacks : z.cols();
  // InverseStats gives a mean; its total is an integer (exact sums over any split of the pairs).
  if (o.warm_start) newton_iterations += std::llround(s.mean_newton_iterations * static_cast<double>(z.cols()));
}

namespace {

// One block of pairs, stepped through the time samples together.
void PlanBlock(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
               const Eigen::Matrix2Xd& x0, const Eigen::Matrix2Xd& xg, BlockZPaths& paths, Trajectory* out,
               PlanStats* stats, std::mutex* mutex) {
  const Eigen::Index B = x0.cols();
  const int N = static_cast<int>(times.size());
  // x(t_k) in model coordinates for the whole block: column k * B + b; Y, J:
  // g and G there (the warm-started inverse of sample k + 1 evaluates them).
  const Eigen::Index NB = static_cast<Eigen::Index>(N) * B;
  Eigen::Matrix2Xd X(2, NB), Z(2, NB);
  PointBatch Y(2, NB);
  Eigen::MatrixXd J(4, NB);
  X.leftCols(B) = x0;
  paths.Samples(0, times(0), Z.leftCols(B));
  BlockInverse invert(g, o);
  Eigen::Matrix2Xd zk(2, B), xk;
  StartEvaluation at_start;
  for (int k = 1; k < N; ++k) {
    paths.Samples(k, times(k), zk);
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
    tr.z_distance = paths.Length(b);
    // The finite-time flow follows its z-path at constant speed lambda.
    if (o.flow == Flow::kFiniteTime) tr.finite_time_arrival = tr.z_distance / o.lambda;
    for (int k = 0; k < N; ++k) {
      const Eigen::Index c = static_cast<Eigen::Index>(k) * B + b;
      tr.x_world.col(k) = Xw.col(c);
      tr.z.col(k) = Z.col(c);
      const Eigen::Map<const Eigen::Matrix2d> G(J.col(c).data());
      const Eigen::Vector2d zdot = paths.SampleVelocity(b, k, times(k), Y.col(c));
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
  paths.Refine(g, n, o, times, X, J, out, invert);
  // Arrival: the last sample outside the tolerance brackets the time; bisect
  // all bracketed pairs of the block together.
  std::vector<Eigen::Index> active;
  std::vector<double> lo, hi;
  std::vector<int> lo_sample;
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
    lo_sample.push_back(last_out);
  }
  if (!active.empty()) {
    const Eigen::Index A = static_cast<Eigen::Index>(active.size());
    Eigen::Matrix2Xd guess(2, A), zm(2, A), xm;
    for (Eigen::Index a = 0; a < A; ++a)
      guess.col(a) = X.col(static_cast<Eigen::Index>(lo_sample[static_cast<size_t>(a)]) * B + active[a]);
    for (int it = 0; it < o.arrival_bisections; ++it) {
      for (Eigen::Index a = 0; a < A; ++a) zm.col(a) = paths.At(active[a], 0.5 * (lo[a] + hi[a]));
      invert(zm, guess, &xm);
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
  stats->inverses += invert.inverses;
  stats->cold_fallbacks += invert.cold_fallbacks;
  stats->newton_iterations += invert.newton_iterations;
  stats->trajectories += B;
}

}  // namespace

std::vector<std::pair<size_t, size_t>> WholeBlocks(const std::vector<Eigen::Index>& pairs, Eigen::Index all,
                                                   const char* who) {
  const Eigen::Index K = PairBlockSize(all);
  // [first, end) of `pairs` is block pairs[first] / K.
  std::vector<std::pair<size_t, size_t>> blocks;
  for (size_t q = 0; q < pairs.size();) {
    const Eigen::Index b = pairs[q] / K, lo = b * K, hi = std::min(all, lo + K);
    for (Eigen::Index p = lo; p < hi; ++p)
      if (!(q + static_cast<size_t>(p - lo) < pairs.size() && pairs[q + static_cast<size_t>(p - lo)] == p))
        ThrowInternal(std::string(who) + ": the pairs must be whole blocks of PairBlockSize, increasing");
    blocks.push_back({q, q + static_cast<size_t>(hi - lo)});
    q += static_cast<size_t>(hi - lo);
  }
  return blocks;
}

void GatherPairEnds(const std::vector<Eigen::Index>& pairs, size_t first, size_t end,
                    const Eigen::Ref<const Eigen::MatrixXd>& starts, const Eigen::Ref<const Eigen::MatrixXd>& goals,
                    Eigen::Matrix2Xd* a, Eigen::Matrix2Xd* b) {
  const Eigen::Index B = static_cast<Eigen::Index>(end - first), G = goals.cols();
  a->resize(2, B);
  b->resize(2, B);
  for (Eigen::Index k = 0; k < B; ++k) {
    const Eigen::Index p = pairs[first + static_cast<size_t>(k)];
    a->col(k) = starts.col(p / G);
    b->col(k) = goals.col(p % G);
  }
}

std::vector<Trajectory> PlanBlocks(
    const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::Matrix2Xd& starts_model,
    const Eigen::Matrix2Xd& goals_model, const std::vector<Eigen::Index>& pairs,
    const std::vector<std::pair<size_t, size_t>>& blocks,
    const std::function<std::unique_ptr<BlockZPaths>(size_t first, size_t end)>& paths_of,
    std::chrono::steady_clock::time_point clock, PlanStats* stats_out) {
  const Eigen::VectorXd times = SampleTimes(o);
  std::vector<Trajectory> out(pairs.size());
  PlanStats stats;
  std::mutex mutex;
  tbb::parallel_for(size_t{0}, blocks.size(), [&](size_t k) {
    const auto [first, end] = blocks[k];
    Eigen::Matrix2Xd x0, xg;
    GatherPairEnds(pairs, first, end, starts_model, goals_model, &x0, &xg);
    const std::unique_ptr<BlockZPaths> paths = paths_of(first, end);
    PlanBlock(g, n, o, times, x0, xg, *paths, out.data() + first, &stats, &mutex);
  });
  if (!o.warm_start) stats.newton_iterations = 0;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  if (stats_out) *stats_out = stats;
  return out;
}

}  // namespace diffeocert::planner
