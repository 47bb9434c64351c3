#include <diffeocert/geometry/predicates.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

namespace diffeocert::geometry {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using P = Kernel::Point_2;
}  // namespace

int Orientation(const Point2& a, const Point2& b, const Point2& c) {
  switch (CGAL::orientation(P(a.x(), a.y()), P(b.x(), b.y()), P(c.x(), c.y()))) {
    case CGAL::LEFT_TURN:
      return 1;
    case CGAL::RIGHT_TURN:
      return -1;
    default:
      return 0;
  }
}

std::vector<Point2> ConvexHull(const std::vector<Point2>& points) {
  std::vector<P> in, out;
  in.reserve(points.size());
  for (const auto& p : points) in.emplace_back(p.x(), p.y());
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));  // CCW, extreme points only
  std::vector<Point2> hull;
  hull.reserve(out.size());
  for (const auto& p : out) hull.emplace_back(p.x(), p.y());
  return hull;
}

std::vector<Point2> ConvexHull(const SafeSet& set) {
  std::vector<Point2> all;
  for (const auto& poly : set.polygons()) {
    all.insert(all.end(), poly.outer.vertices.begin(), poly.outer.vertices.end());
    for (const auto& h : poly.holes) all.insert(all.end(), h.vertices.begin(), h.vertices.end());
  }
  return ConvexHull(all);
}

}  // namespace diffeocert::geometry
