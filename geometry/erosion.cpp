#include <diffeocert/geometry/erosion.h>

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>
#include <CGAL/minkowski_sum_2.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>

namespace diffeocert::geometry {

namespace {

using K = CGAL::Epeck;
using Polygon = CGAL::Polygon_2<K>;
using Pwh = CGAL::Polygon_with_holes_2<K>;
using PolygonSet = CGAL::Polygon_set_2<K>;

Polygon ToCgal(const Ring& ring) {
  Polygon p;
  for (const Point2& v : ring.vertices) p.push_back(K::Point_2(v.x(), v.y()));
  return p;
}

Ring ToRing(const Polygon& p) {
  Ring r;
  for (auto it = p.vertices_begin(); it != p.vertices_end(); ++it)
    r.vertices.emplace_back(CGAL::to_double(it->x()), CGAL::to_double(it->y()));
  return r;
}

// A regular polygon around the origin that contains the closed disk of radius
// r: vertices at a radius a little above r / cos(pi / n); every edge's
// distance to the origin checked >= r exactly.
Polygon Circumscribing(double r, int n) {
  const double R = r / std::cos(M_PI / n) * (1 + 1e-9);
  Polygon p;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    p.push_back(K::Point_2(R * std::cos(t), R * std::sin(t)));
  }
  const K::FT r2 = K::FT(r) * K::FT(r);
  for (int k = 0; k < n; ++k) {
    const K::Point_2& a = p[k];
    const K::Point_2& b = p[(k + 1) % n];
    // dist(origin, line ab)^2 = cross(a, b)^2 / |b - a|^2
    const K::FT cross = a.x() * b.y() - a.y() * b.x();
    const K::FT len2 = CGAL::squared_distance(a, b);
    if (cross * cross < r2 * len2) ThrowInternal("erosion: the footprint polygon does not contain the disk");
  }
  if (p.orientation() != CGAL::COUNTERCLOCKWISE) p.reverse_orientation();
  return p;
}

}  // namespace

Erosion ErodeSafeSet(const SafeSet& set, double rho, int sides) {
  if (!(rho >= 0) || !std::isfinite(rho)) ThrowUsageError("--robot-radius must be a finite number >= 0");
  if (sides < 8) ThrowUsageError("erosion: at least 8 sides");
  Erosion out{set, rho, 0, sides};
  if (rho == 0) return out;
  const Box box = set.BoundingBox();
  const double grow = 2 * rho + 1;
  const double extent =
      std::max({std::fabs(box.lo.x()), std::fabs(box.lo.y()), std::fabs(box.hi.x()), std::fabs(box.hi.y())}) + grow;
  out.margin = 8 * std::numeric_limits<double>::epsilon() * extent;

  PolygonSet safe;
  for (const PolygonWithHoles& pw : set.polygons()) {
    Polygon outer = ToCgal(pw.outer);
    if (outer.orientation() != CGAL::COUNTERCLOCKWISE) outer.reverse_orientation();
    std::vector<Polygon> holes;
    for (const Ring& h : pw.holes) {
      Polygon hp = ToCgal(h);
      if (hp.orientation() != CGAL::CLOCKWISE) hp.reverse_orientation();
      holes.push_back(hp);
    }
    safe.join(Pwh(outer, holes.begin(), holes.end()));
  }
  Polygon frame;
  frame.push_back(K::Point_2(box.lo.x() - grow, box.lo.y() - grow));
  frame.push_back(K::Point_2(box.hi.x() + grow, box.lo.y() - grow));
  frame.push_back(K::Point_2(box.hi.x() + grow, box.hi.y() + grow));
  frame.push_back(K::Point_2(box.lo.x() - grow, box.hi.y() + grow));
  PolygonSet obstacles(frame);
  obstacles.difference(safe);
  std::vector<Pwh> parts;
  obstacles.polygons_with_holes(std::back_inserter(parts));

  const Polygon footprint = Circumscribing(rho + out.margin, sides);
  PolygonSet forbidden;
  for (const Pwh& part : parts) forbidden.join(CGAL::minkowski_sum_2(part, footprint));
  PolygonSet eroded = safe;
  eroded.difference(forbidden);
  std::vector<Pwh> result;
  eroded.polygons_with_holes(std::back_inserter(result));
  std::vector<PolygonWithHoles> polygons;
  for (const Pwh& pw : result) {
    if (pw.is_unbounded()) ThrowInternal("erosion: unbounded result");
    PolygonWithHoles p;
    p.outer = ToRing(pw.outer_boundary());
    for (auto h = pw.holes_begin(); h != pw.holes_end(); ++h) p.holes.push_back(ToRing(*h));
    polygons.push_back(std::move(p));
  }
  if (polygons.empty())
    ThrowDataError(set.source() + ": nothing is left after eroding by the robot radius " + FormatDouble(rho));
  out.set = SafeSet::FromPolygons(std::move(polygons), set.source() + " eroded by " + FormatDouble(rho));
  return out;
}

}  // namespace diffeocert::geometry
