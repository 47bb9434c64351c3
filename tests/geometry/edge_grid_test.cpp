// The spatial index behind SafeSet::Locate / DistanceToBoundary /
// DiskInInterior against brute force over every ring and edge with CGAL's
// exact predicates (the implementation SafeSet used before the grid), on
// boundaries with holes, islands, collinear runs and query points placed on
// vertices, on edges and on the horizontal lines through vertices.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/geometry/geometry_test_util.h"
#include "tools/scale_inputs.h"
#include <diffeocert/geometry/edge_grid.h>
#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::geometry {
namespace {

using testing::Polygon;
using testing::Rect;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using KPoint = Kernel::Point_2;

// Reference: the number of rings around p by CGAL::bounded_side_2, ring by ring.
Location BruteLocate(const SafeSet& set, const Point2& p) {
  const KPoint q(p.x(), p.y());
  int around = 0;
  for (const PolygonWithHoles& poly : set.polygons()) {
    for (std::size_t r = 0; r <= poly.holes.size(); ++r) {
      const Ring& ring = r == 0 ? poly.outer : poly.holes[r - 1];
      std::vector<KPoint> pts;
      for (const Point2& v : ring.vertices) pts.emplace_back(v.x(), v.y());
      const CGAL::Bounded_side side = CGAL::bounded_side_2(pts.begin(), pts.end(), q, Kernel());
      if (side == CGAL::ON_BOUNDARY) return Location::kOnBoundary;
      around += side == CGAL::ON_BOUNDED_SIDE;
    }
  }
  return around % 2 ? Location::kInside : Location::kOutside;
}

double BruteDistance(const SafeSet& set, const Point2& p) {
  double best = std::numeric_limits<double>::infinity();
  const KPoint q(p.x(), p.y());
  for (const BoundaryEdge& e : set.BoundaryEdges())
    best = std::min(best,
                    CGAL::squared_distance(q, Kernel::Segment_2(KPoint(e.a.x(), e.a.y()), KPoint(e.b.x(), e.b.y()))));
  return std::sqrt(best);
}

// Points that stress the ray casting: every vertex, edge midpoints, points
// left and right of vertices on their horizontal line, and random points.
std::vector<Point2> Queries(const SafeSet& set, int random_count, uint64_t seed, int edge_stride = 1) {
  std::vector<Point2> q;
  const Box box = set.BoundingBox();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(box.lo.x() - 1, box.hi.x() + 1), uy(box.lo.y() - 1, box.hi.y() + 1);
  const std::vector<BoundaryEdge> edges = set.BoundaryEdges();
  for (std::size_t i = 0; i < edges.size(); i += static_cast<std::size_t>(edge_stride)) {
    const BoundaryEdge& e = edges[i];
    q.push_back(e.a);
    q.push_back(0.5 * (e.a + e.b));
    q.emplace_back(e.a.x() - 0.37, e.a.y());
    q.emplace_back(e.a.x() + 0.37, e.a.y());
    q.emplace_back(ux(rng), e.a.y());
  }
  for (int i = 0; i < random_count; ++i) q.emplace_back(ux(rng), uy(rng));
  return q;
}

void ExpectMatchesBruteForce(const SafeSet& set, int random_count, uint64_t seed, int edge_stride = 1) {
  int inside = 0, boundary = 0;
  for (const Point2& p : Queries(set, random_count, seed, edge_stride)) {
    const Location want = BruteLocate(set, p);
    ASSERT_EQ(static_cast<int>(set.Locate(p)), static_cast<int>(want)) << "at (" << p.x() << ", " << p.y() << ")";
    inside += want == Location::kInside;
    boundary += want == Location::kOnBoundary;
    ASSERT_EQ(set.DistanceToBoundary(p), BruteDistance(set, p)) << "at (" << p.x() << ", " << p.y() << ")";
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(boundary, 0);
}

TEST(EdgeGridTest, CorridorMatchesBruteForce) { ExpectMatchesBruteForce(SafeSet::Corridor(), 20000, 1); }

TEST(EdgeGridTest, HolesIslandsAndCollinearRuns) {
  // Outer square with collinear vertices on its bottom edge, two holes, and
  // an island polygon inside the first hole (with its own hole).
  Ring outer = testing::MakeRing({{0, 0}, {2, 0}, {5, 0}, {7, 0}, {10, 0}, {10, 10}, {0, 10}});
  const SafeSet set = SafeSet::FromPolygons(
      {Polygon(outer, {Rect(1, 1, 5, 5), Rect(6, 6, 9, 7), testing::MakeRing({{6, 1}, {9, 2}, {7, 4}})}),
       Polygon(Rect(2, 2, 4, 4), {Rect(2.5, 2.5, 3, 3)})},
      "test");
  ExpectMatchesBruteForce(set, 20000, 2);
  EXPECT_EQ(set.Locate({3.2, 3.2}), Location::kInside);   // on the island
  EXPECT_EQ(set.Locate({2.7, 2.7}), Location::kOutside);  // in the island's hole
  EXPECT_EQ(set.Locate({1.5, 1.5}), Location::kOutside);  // in the hole around the island
  EXPECT_EQ(set.Locate({5, 0}), Location::kOnBoundary);   // a collinear vertex
}

TEST(EdgeGridTest, ManyVerticesMatchBruteForce) {
  const SafeSet set = SafeSet::FromPolygons(tools::NoisyCorridor(20000, 2e-3, 3), "noisy");
  ExpectMatchesBruteForce(set, 2000, 3, 10);
}

TEST(EdgeGridTest, StarWithSpikesAcrossManyCells) {
  // Long thin spikes cross many cells: registrations must cover every cell.
  std::vector<Point2> v;
  const int n = 400;
  for (int k = 0; k < n; ++k) {
    const double t = 2 * M_PI * k / n;
    const double r = k % 2 ? 1.0 : 10.0 + std::sin(7 * t);
    v.emplace_back(r * std::cos(t), r * std::sin(t));
  }
  ExpectMatchesBruteForce(SafeSet::FromPolygons({Polygon(testing::MakeRing(v))}, "star"), 20000, 4);
}

TEST(EdgeGridTest, DiskInInteriorMatchesBruteForce) {
  const SafeSet set = SafeSet::FromPolygons(tools::NoisyCorridor(5000, 2e-3, 5), "noisy");
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-8.5, 8.5), rad(0.0, 1.5);
  int inside = 0;
  for (int i = 0; i < 3000; ++i) {
    const Point2 c(u(rng), u(rng));
    const double r = rad(rng);
    // Reference: centre inside and every edge further than r (double distance
    // far from r so rounding cannot decide differently).
    const double d = BruteDistance(set, c);
    if (std::abs(d - r) < 1e-9) continue;
    const bool want = BruteLocate(set, c) == Location::kInside && d > r;
    ASSERT_EQ(set.DiskInInterior(c, r), want) << c.transpose() << " r " << r;
    inside += want;
  }
  EXPECT_GT(inside, 100);
}

TEST(EdgeGridTest, MemoryIsLinearInTheEdges) {
  const SafeSet set = SafeSet::FromPolygons(tools::NoisyCorridor(100000, 1e-3, 6), "noisy");
  const internal::EdgeGrid grid(set.BoundaryEdges());
  EXPECT_LT(grid.MemoryBytes(), 40u * 100000u);  // bytes per edge, registrations and cells
  EXPECT_GE(static_cast<double>(grid.columns()) * grid.rows(), 0.5 * 100000);
}

}  // namespace
}  // namespace diffeocert::geometry
