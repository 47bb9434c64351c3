// The block planner that the straight z-lines (PlanPairList,
// planner/trajectories.h) and the sphere world's shortest z-paths
// (PlanSphereWorldPairList, planner/sphere_world_paths.h) share. A block of
// pairs is stepped through the time samples together, each step one batched
// inverse warm-started from the previous sample (the cold inverse as its
// fallback); then the samples' velocities and residuals, the path refined
// between the samples, the arrival time by bisection, and the counts. Only
// z(t) differs between the two planners, and how the path is refined between
// samples (exact corners on straight z-pieces, chords along arcs): both are a
// BlockZPaths.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::planner {

// The batched inverse of every sample, bisection and refinement step:
// warm-started from `guess` (PlanOptions::warm_start) or cold, counted.
class BlockInverse {
 public:
  BlockInverse(const DiffeoMap& g, const PlanOptions& options) : g_(g), options_(options) {}
  // x = g^{-1}(z) column by column; `at_start` (warm starts only) receives g and G at the guesses.
  void operator()(const Eigen::Matrix2Xd& z, const Eigen::Matrix2Xd& guess, Eigen::Matrix2Xd* x,
                  StartEvaluation* at_start = nullptr);
  int64_t inverses = 0, cold_fallbacks = 0, newton_iterations = 0;

 private:
  const DiffeoMap& g_;
  const PlanOptions& options_;
};

// The z-paths of a block's B pairs, as the block planner asks for them.
class BlockZPaths {
 public:
  virtual ~BlockZPaths() = default;
  // z(t_k) of every pair (the columns of `z`, 2 x B) at sample k, asked for
  // k = 0, 1, ... in order (an implementation may keep per-pair hints).
  virtual void Samples(int k, double t, Eigen::Ref<Eigen::Matrix2Xd> z) = 0;
  // z(t) of pair b at any time (the arrival bisection).
  virtual Eigen::Vector2d At(Eigen::Index b, double t) const = 0;
  // zdot of pair b at sample k (time t), g(x(t_k)) = y there: the sample's velocity is G^{-1} zdot.
  virtual Eigen::Vector2d SampleVelocity(Eigen::Index b, int k, double t, const Eigen::Vector2d& y) const = 0;
  // The z-path's length (Trajectory::z_distance).
  virtual double Length(Eigen::Index b) const = 0;
  // Path length, path points and the largest speed between the samples (and
  // Trajectory::path_world with PlanOptions::keep_refined_path). X, J: x(t_k)
  // in model coordinates and G there, column k * B + b; out[b] holds the
  // sampled trajectory (its path_length the samples' polyline).
  virtual void Refine(const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::VectorXd& times,
                      const Eigen::Matrix2Xd& X, const Eigen::MatrixXd& J, Trajectory* out, BlockInverse& invert) = 0;
};

// `pairs` (indices i * goals + j of `all` pairs) as whole blocks of
// PairBlockSize(all), increasing: the ranges [first, end) of `pairs`.
// ThrowInternal "<who>: the pairs must be whole blocks ..." otherwise.
std::vector<std::pair<size_t, size_t>> WholeBlocks(const std::vector<Eigen::Index>& pairs, Eigen::Index all,
                                                   const char* who);

// The ends of pairs [first, end) of `pairs` (indices i * goals + j): columns
// b of *a and *b are starts.col(i) and goals.col(j) of pair first + b.
void GatherPairEnds(const std::vector<Eigen::Index>& pairs, size_t first, size_t end,
                    const Eigen::Ref<const Eigen::MatrixXd>& starts, const Eigen::Ref<const Eigen::MatrixXd>& goals,
                    Eigen::Matrix2Xd* a, Eigen::Matrix2Xd* b);

// Every block in parallel (TBB): block [first, end) of `pairs` from the model
// points starts_model.col(p / goals) to goals_model.col(p % goals) along
// paths_of(first, end). Stats are sums over the blocks; seconds from `clock`.
std::vector<Trajectory> PlanBlocks(
    const DiffeoMap& g, const Normalization& n, const PlanOptions& o, const Eigen::Matrix2Xd& starts_model,
    const Eigen::Matrix2Xd& goals_model, const std::vector<Eigen::Index>& pairs,
    const std::vector<std::pair<size_t, size_t>>& blocks,
    const std::function<std::unique_ptr<BlockZPaths>(size_t first, size_t end)>& paths_of,
    std::chrono::steady_clock::time_point clock, PlanStats* stats);

}  // namespace diffeocert::planner
