// Statements S3, S4, S5 and S6 of certificates.md, *measured* on samples of
// the certified set X' = g^{-1}(B(c, r)) (a grid, kept where |g(x) - c| < r):
// local bi-Lipschitz constants (singular values of G), the velocity bound of
// Thm 1(2) with local constants beside the paper's structural one, the
// overshoot constant kappa, the push-forward identity G f = lambda (z* - z)
// and the barrier condition dh/dt + 2 lambda h >= 0 for the implemented f.
// These are sampled, not proved: the report says so ("measured").
#pragma once

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"

namespace diffeocert::verify {

struct LocalBoundsOptions {
  int grid = 100;        // grid points per axis over the safe set's bounding box
  double lambda = 1.0;   // rate of the planner
  int goals = 16;        // goals x* drawn from the samples for f(x, x*)
};

struct LocalBoundsResult {
  int samples = 0;
  double sigma_min = 0, sigma_max = 0;  // over samples of sigma(G(x))
  Eigen::Vector2d sigma_min_at = Eigen::Vector2d::Zero(), sigma_max_at = Eigen::Vector2d::Zero();  // world
  double structural_mu = 0, structural_nu = 0;  // 0 when the map has none
  double kappa_local = 0;        // sigma_max / sigma_min (sampled)
  double kappa_structural = 0;   // nu_g / mu_g (paper's eq. x-exp-stable)
  double velocity_bound_paper = 0;  // D lambda / mu_g with D = 2r (Cor. 1)
  double velocity_bound_local = 0;  // 2 r lambda / sigma_min
  double max_velocity_sampled = 0;  // max |f(x, x*)| over samples and goals
  double max_pushforward_residual = 0;  // max |G f - lambda (z* - z)| / max(1, |z* - z|)
  double min_barrier_margin = 0;        // min of (dh/dt + 2 lambda h) / (lambda r^2), should be >= 0
  double seconds = 0;
};

LocalBoundsResult MeasureLocalBounds(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                     const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                                     const LocalBoundsOptions& options = {});

}  // namespace diffeocert::verify
