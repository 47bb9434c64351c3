// How much of the safe set the certified set X' = g^{-1}(B(c, r)) covers:
// area(X') / area(X_safe), X' approximated by the polygon through points of its
// boundary curve g^{-1}(c + r (cos th, sin th)), refined until the area is
// stable (relative change below the tolerance), area by CGAL. A measurement,
// not a proof: the certificate of X' ⊂ X_safe is the boundary clearance.
#pragma once

#include <vector>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"

namespace diffeocert::verify {

struct CoverageOptions {
  int initial_points = 256;
  int max_points = 16384;
  double relative_tolerance = 2e-4;  // stop when doubling changes the area less than this
};

struct CoverageResult {
  double value = 0;          // area(X') / area(X_safe)
  double area = 0;           // area(X'), world units
  double safe_area = 0;
  int points = 0;            // polygon vertices used
  double last_change = 0;    // relative area change of the last doubling
  double max_inverse_residual = 0;
  bool simple = true;        // the polygon is simple (it should be: g is a homeomorphism)
  std::vector<Eigen::Vector2d> boundary_world;  // the polygon, for figures
  double seconds = 0;
};

CoverageResult MeasureCoverage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                               const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                               const CoverageOptions& options = {});

}  // namespace diffeocert::verify
