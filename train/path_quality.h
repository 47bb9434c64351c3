// How good the planner's paths are for a robot: over a fixed all-pairs set
// of starts and goals inside the certified set X' = g^{-1}(B(c, r)), the
// path x(s) = g^{-1}(z_a + s (z_b - z_a)), s in [0, 1] (the straight z-line
// every planner of the paper follows, whatever its time law), against the
// shortest path inside the safe set:
//  - length ratio: length of x(.) over the geodesic distance from a to b;
//  - speed ratio: max over the path of |dx/ds| over its median. |dx/ds| =
//    |G(x)^{-1} (z_b - z_a)| is the robot's speed per unit of z-speed, so
//    this is exactly the speed ratio of the finite-time planner (constant
//    z-speed, docs/proofs.md S8) and the exponential planner's speed
//    relative to its e^{-lambda t} profile; 1 for an isometry.
// The points: a square grid (grid_step, world units, cell centres of the
// set's bounding box) kept where the point is at least wall_margin inside the
// safe set and inside X'; every unordered pair (the path from b to a is the
// same curve).
#pragma once

#include <Eigen/Core>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert::train {

struct PathQualityOptions {
  double grid_step = 2.0;    // world units between candidate points
  double wall_margin = 0.5;  // world units
  int samples = 128;         // points per path, uniform in s
};

struct PathQuality {
  int candidates = 0;  // grid points inside the safe set with the margin
  int points = 0;      // of which inside X'
  int pairs = 0;
  double length_ratio_median = 0, length_ratio_p95 = 0, length_ratio_max = 0;
  double speed_ratio_median = 0, speed_ratio_p95 = 0, speed_ratio_max = 0;
  double max_inverse_residual = 0;  // max |g(x(s)) - z(s)| / max(1, |z(s)|)
  double seconds = 0;
};

// `center` and `radius` in z-space (the certificate's c and r).
PathQuality MeasurePathQuality(const DiffeoMap& g, const geometry::SafeSet& set, const Normalization& normalization,
                               const Eigen::Vector2d& center, double radius, const PathQualityOptions& options = {});

// The q-quantile (0 <= q <= 1) by the nearest-rank rule; 0 for no values.
double Quantile(std::vector<double> values, double q);

}  // namespace diffeocert::train
