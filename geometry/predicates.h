// Exact planar predicates and the exact convex hull (CGAL's exact-predicates
// kernel on the double inputs: no rounding in the decisions). Used by proof
// engines that must never misjudge an orientation (verify/convex_cell).
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry {

// Sign of the orientation of (a, b, c): +1 left turn, -1 right turn, 0 collinear. Exact.
int Orientation(const Point2& a, const Point2& b, const Point2& c);

// Extreme points of the convex hull of `points`, counter-clockwise, without
// collinear points (exact predicates; the points are the input doubles).
std::vector<Point2> ConvexHull(const std::vector<Point2>& points);

// The convex hull of every ring vertex of the safe set.
std::vector<Point2> ConvexHull(const SafeSet& set);

}  // namespace diffeocert::geometry
