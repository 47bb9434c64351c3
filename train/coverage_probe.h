// Quick, sampled (not certified) estimates of what the certificate measures,
// for the training log: r* = min over dense boundary samples of
// |g(x) - g(goal)|, the share of a grid over the set's interior with
// |g(x) - g(goal)| < r* (coverage), and the local constants sampled on that
// part of the grid (every other grid line): singular values of G, their
// ratio (local kappa) and the velocity bound of Thm 1(2) with them.
#pragma once

#include <Eigen/Core>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet_params.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/train/bilipnet_gradient.h>

namespace diffeocert::train {

struct CoverageEstimate {
  double r_star = 0;
  Eigen::Vector2d r_star_witness = Eigen::Vector2d::Zero();  // world
  double coverage = 0;                                       // covered / grid_points
  int grid_points = 0, covered = 0;
  // Sampled on the covered grid points (labelled "sampled" wherever shown).
  int jacobian_points = 0;
  double sigma_min = 0, sigma_max = 0;  // of G in model coordinates
  double kappa_local = 0;               // sigma_max / sigma_min
  // lambda = 1: max over the samples of (r* + |g(x) - c|) / sigma_min(G(x)),
  // the per-point bound on |f(x, x*)| for any x* in X'; model and world units.
  double velocity_bound = 0, velocity_bound_world = 0;
};

// The most grid points a probe lays on the safe set's bounding box
// (coverage_grid_step is refused, Error(kDataError), if it asks for more).
inline constexpr int64_t kMaxCoverageGridPoints = 10'000'000;

class CoverageProbe {
 public:
  CoverageProbe(const geometry::SafeSet& set, const Eigen::Vector2d& goal_world, const Normalization& normalization,
                int boundary_samples, double grid_step);
  CoverageEstimate Estimate(const DifferentiableBiLipNet& net, bool parallel) const;

 private:
  Eigen::VectorXd goal_;
  double world_per_model_ = 1;  // 1 / scale (isotropic normalisations)
  Eigen::MatrixXd boundary_world_, boundary_, grid_;
  std::vector<char> jacobian_point_;  // grid points on every other grid line
};

CoverageEstimate EstimateCoverage(const BiLipNetParams& params, const geometry::SafeSet& set,
                                  const Eigen::Vector2d& goal_world, const Normalization& normalization,
                                  int boundary_samples = 20000, double grid_step = 0.05);

}  // namespace diffeocert::train
