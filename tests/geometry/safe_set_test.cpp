// SafeSet construction, validation and queries. Expected numbers are worked
// out by hand from the coordinates (areas, perimeters, distances), not taken
// from the implementation.

#include <diffeocert/geometry/safe_set.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "tests/geometry/geometry_test_util.h"
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

using testing::MakeRing;
using testing::Polygon;
using testing::Rect;

constexpr double kMargin = 1e-9;

SafeSet FromOne(PolygonWithHoles polygon) { return SafeSet::FromPolygons({polygon}, "test"); }

// [0, 10]^2 with the hole [2, 4]^2: area 100 - 4, perimeter 40 + 8.
SafeSet SquareWithHole() { return FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(2, 2, 4, 4)})); }

double SignedArea(const Ring& ring) {
  double twice = 0.0;
  const auto& v = ring.vertices;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const Point2& a = v[k];
    const Point2& b = v[(k + 1) % v.size()];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return twice / 2;
}

// ----------------------------------------------------------------------------
// The corridor: the 16 x 16 square minus the obstacle
//   [-2, 2] x [-8, 0]  u  [-6, 6] x [0, 4]  u  [-6, -4] x [-4, 0]  u  [4, 6] x [-4, 0]
// of area 32 + 48 + 8 + 8 = 96, so 256 - 96 = 160. The two pockets
// [-4, -2] x [-4, 0] and [2, 4] x [-4, 0] belong to the safe set.

TEST(CorridorTest, AreaPerimeterAndBox) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_EQ(corridor.source(), "corridor");
  ASSERT_EQ(corridor.polygons().size(), 1u);
  EXPECT_EQ(corridor.polygons()[0].outer.vertices.size(), 16u);
  EXPECT_TRUE(corridor.polygons()[0].holes.empty());
  EXPECT_DOUBLE_EQ(corridor.Area(), 160.0);
  // Edge lengths in ring order: 6 8 2 4 2 8 12 8 2 4 2 8 6 16 16 16.
  EXPECT_DOUBLE_EQ(corridor.Perimeter(), 120.0);
  const Box box = corridor.BoundingBox();
  EXPECT_EQ(box.lo, Point2(-8, -8));
  EXPECT_EQ(box.hi, Point2(8, 8));
}

TEST(CorridorTest, GoalsAreInside) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_EQ(corridor.Locate(CorridorScenario::TrainingGoal()), Location::kInside);
  EXPECT_EQ(corridor.Locate(CorridorScenario::UnseenGoal()), Location::kInside);  // right pocket
}

TEST(CorridorTest, Locate) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_EQ(corridor.Locate({-7, -7}), Location::kInside);
  EXPECT_EQ(corridor.Locate({-3, -1}), Location::kInside);   // left pocket
  EXPECT_EQ(corridor.Locate({0, -4}), Location::kOutside);   // obstacle stem
  EXPECT_EQ(corridor.Locate({0, 2}), Location::kOutside);    // obstacle bar
  EXPECT_EQ(corridor.Locate({-5, -2}), Location::kOutside);  // obstacle left leg
  EXPECT_EQ(corridor.Locate({9, 0}), Location::kOutside);
  EXPECT_EQ(corridor.Locate({-2, -4}), Location::kOnBoundary);  // on an edge
  EXPECT_EQ(corridor.Locate({-4, 0}), Location::kOnBoundary);   // on a vertex
  EXPECT_EQ(corridor.Locate({8, 3.25}), Location::kOnBoundary);
  EXPECT_EQ(corridor.Locate({0, -8}), Location::kOutside);  // the stem's open end
  EXPECT_TRUE(corridor.ContainsInterior({0, 6}));
  EXPECT_FALSE(corridor.ContainsInterior({-2, -4}));
}

TEST(CorridorTest, LocateIsExactNextToAnEdge) {
  const SafeSet corridor = SafeSet::Corridor();
  // The edge x = -2 (y in [-8, 0]): one ulp to either side decides.
  EXPECT_EQ(corridor.Locate({std::nextafter(-2.0, -3.0), -4}), Location::kInside);
  EXPECT_EQ(corridor.Locate({std::nextafter(-2.0, 0.0), -4}), Location::kOutside);
}

TEST(CorridorTest, DistanceToBoundary) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({-7, -7}), 1.0);  // the corner walls
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({0, 6}), 2.0);    // y = 8 and y = 4
  // Nearest is the obstacle corner (-4, -4): sqrt(0.5^2 + 0.5^2).
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({-3.5, -4.5}), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({-2, -4}), 0.0);
  // Outside points measure to the boundary too: (0, -4) is 2 from x = +-2.
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({0, -4}), 2.0);
  EXPECT_DOUBLE_EQ(corridor.DistanceToBoundary({11, 12}), 5.0);  // corner (8, 8)
}

TEST(CorridorTest, DiskInInteriorAtMargin) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_TRUE(corridor.DiskInInterior({-7, -7}, 1.0 - kMargin));
  EXPECT_FALSE(corridor.DiskInInterior({-7, -7}, 1.0));  // the closed disk touches
  EXPECT_FALSE(corridor.DiskInInterior({-7, -7}, 1.0 + kMargin));
  EXPECT_TRUE(corridor.DiskInInterior({0, 6}, 2.0 - kMargin));
  EXPECT_FALSE(corridor.DiskInInterior({0, 6}, 2.0));
  EXPECT_TRUE(corridor.DiskInInterior({-3.5, -4.5}, std::sqrt(0.5) - kMargin));
  EXPECT_FALSE(corridor.DiskInInterior({-3.5, -4.5}, std::sqrt(0.5) + kMargin));
  EXPECT_TRUE(corridor.DiskInInterior({-7, -7}, 0.0));
  EXPECT_FALSE(corridor.DiskInInterior({0, -4}, 0.5));    // centre outside
  EXPECT_FALSE(corridor.DiskInInterior({-2, -4}, 0.0));   // centre on the boundary
  EXPECT_FALSE(corridor.DiskInInterior({0, -4}, 100.0));  // covers everything
}

TEST(DiskInInteriorTest, DecidesWithinOneUlp) {
  // Triangle with hypotenuse x + y = 4: (1, 1) is sqrt(2) from it exactly.
  // The double sqrt(2) is above the true value, its predecessor below.
  const SafeSet triangle = FromOne(Polygon(MakeRing({{0, 0}, {4, 0}, {0, 4}})));
  const double r = std::sqrt(2.0);
  ASSERT_GT(r * r, 2.0);  // documents the rounding direction the test relies on
  // The legs are 1 away: shrink them out of the way with a bigger triangle.
  const SafeSet big = FromOne(Polygon(MakeRing({{-10, -10}, {14, -10}, {-10, 14}})));
  // (1, 1) to x + y = 4: 2 / sqrt(2) = sqrt(2); legs are 11 away.
  EXPECT_FALSE(big.DiskInInterior({1, 1}, r));
  EXPECT_TRUE(big.DiskInInterior({1, 1}, std::nextafter(r, 0.0)));
  EXPECT_FALSE(triangle.DiskInInterior({1, 1}, 1.0));  // touches both legs
  EXPECT_TRUE(triangle.DiskInInterior({1, 1}, std::nextafter(1.0, 0.0)));
}

TEST(DiskInInteriorTest, ExactTieBreakBeyondIntervals) {
  // (0.1, 0.7) is exactly the double 0.1 from the edge x = 0 of the unit
  // square, and 0.1 * 0.1 is inexact: interval arithmetic cannot separate
  // |p - edge|^2 from r^2 here, so the exact fallback decides.
  const SafeSet square = FromOne(Polygon(Rect(0, 0, 1, 1)));
  EXPECT_FALSE(square.DiskInInterior({0.1, 0.7}, 0.1));
  EXPECT_TRUE(square.DiskInInterior({0.1, 0.7}, std::nextafter(0.1, 0.0)));
  // Same on the far side, x = 1: 1 - 0.9 is not the double 0.1, the distance
  // is exactly 1 - 0.9 = 0.09999999999999997779553950749686919152736663818359375.
  const double gap = 1.0 - 0.9;  // exact by Sterbenz's lemma
  EXPECT_FALSE(square.DiskInInterior({0.9, 0.5}, gap));
  EXPECT_TRUE(square.DiskInInterior({0.9, 0.5}, std::nextafter(gap, 0.0)));
}

TEST(DiskInInteriorTest, HolesCount) {
  const SafeSet set = SquareWithHole();
  // (7, 7): outer walls 3 away, hole corner (4, 4) sqrt(18) away.
  EXPECT_TRUE(set.DiskInInterior({7, 7}, 3.0 - kMargin));
  EXPECT_FALSE(set.DiskInInterior({7, 7}, 3.0));
  // (5, 5): hole corner (4, 4) at sqrt(2), outer walls at 5.
  EXPECT_TRUE(set.DiskInInterior({5, 5}, std::sqrt(2.0) - kMargin));
  EXPECT_FALSE(set.DiskInInterior({5, 5}, std::sqrt(2.0) + kMargin));
  EXPECT_FALSE(set.DiskInInterior({3, 3}, 0.1));  // in the hole
}

TEST(DiskInInteriorTest, RejectsBadRadius) {
  const SafeSet corridor = SafeSet::Corridor();
  EXPECT_THROW(corridor.DiskInInterior({0, 6}, -1.0), std::invalid_argument);
  EXPECT_THROW(corridor.DiskInInterior({0, 6}, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  // A point that is not finite is in no set (g^{-1} of an overflowing model, in a figure).
  EXPECT_EQ(corridor.Locate({std::numeric_limits<double>::quiet_NaN(), 0}), Location::kOutside);
  EXPECT_EQ(corridor.DistanceToBoundary({std::numeric_limits<double>::infinity(), 0}),
            std::numeric_limits<double>::infinity());
}

// ----------------------------------------------------------------------------
// Holes and several polygons.

TEST(SafeSetTest, SquareWithHole) {
  const SafeSet set = SquareWithHole();
  EXPECT_DOUBLE_EQ(set.Area(), 96.0);
  EXPECT_DOUBLE_EQ(set.Perimeter(), 48.0);
  EXPECT_EQ(set.Locate({1, 1}), Location::kInside);
  EXPECT_EQ(set.Locate({3, 3}), Location::kOutside);     // in the hole
  EXPECT_EQ(set.Locate({2, 3}), Location::kOnBoundary);  // on the hole's edge
  EXPECT_EQ(set.Locate({11, 0}), Location::kOutside);
  EXPECT_DOUBLE_EQ(set.DistanceToBoundary({3, 3}), 1.0);
  EXPECT_DOUBLE_EQ(set.DistanceToBoundary({5, 5}), std::sqrt(2.0));
  const Box box = set.BoundingBox();
  EXPECT_EQ(box.lo, Point2(0, 0));
  EXPECT_EQ(box.hi, Point2(10, 10));
}

TEST(SafeSetTest, IslandInAHole) {
  // [0, 10]^2 minus [2, 8]^2, plus the island [4, 6]^2: 100 - 36 + 4.
  const SafeSet set =
      SafeSet::FromPolygons({Polygon(Rect(0, 0, 10, 10), {Rect(2, 2, 8, 8)}), Polygon(Rect(4, 4, 6, 6))}, "test");
  EXPECT_DOUBLE_EQ(set.Area(), 68.0);
  EXPECT_EQ(set.Locate({5, 5}), Location::kInside);
  EXPECT_EQ(set.Locate({3, 3}), Location::kOutside);
  EXPECT_EQ(set.Locate({1, 1}), Location::kInside);
  EXPECT_EQ(set.Locate({4, 5}), Location::kOnBoundary);
  EXPECT_DOUBLE_EQ(set.DistanceToBoundary({5, 5}), 1.0);
}

TEST(SafeSetTest, BoundaryEdgesNameTheirRing) {
  const SafeSet set = SquareWithHole();
  const std::vector<BoundaryEdge> edges = set.BoundaryEdges();
  ASSERT_EQ(edges.size(), 8u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(edges[k].ring, 0);
    EXPECT_EQ(edges[k].index, k);
    EXPECT_EQ(edges[4 + k].ring, 1);
    EXPECT_EQ(edges[4 + k].index, k);
    EXPECT_EQ(edges[k].b, edges[(k + 1) % 4].a);  // a closed chain
  }
  EXPECT_EQ(edges[0].a, Point2(0, 0));
  EXPECT_EQ(edges[0].b, Point2(10, 0));
}

TEST(SafeSetTest, NormalisesOrientation) {
  // Clockwise outer ring and counter-clockwise hole, as a careless file has them.
  const Ring cw_outer = MakeRing({{0, 0}, {0, 10}, {10, 10}, {10, 0}});
  const SafeSet set = FromOne(Polygon(cw_outer, {Rect(2, 2, 4, 4)}));
  const PolygonWithHoles& polygon = set.polygons()[0];
  EXPECT_GT(SignedArea(polygon.outer), 0.0);
  EXPECT_LT(SignedArea(polygon.holes[0]), 0.0);
  // Reversal keeps vertex 0 first.
  const std::vector<Point2> expected = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  EXPECT_EQ(polygon.outer.vertices, expected);
  const std::vector<Point2> expected_hole = {{2, 2}, {2, 4}, {4, 4}, {4, 2}};
  EXPECT_EQ(polygon.holes[0].vertices, expected_hole);
  EXPECT_DOUBLE_EQ(set.Area(), 96.0);
}

TEST(SafeSetTest, DropsRepeatedClosingVertex) {
  const SafeSet set = FromOne(Polygon(MakeRing({{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}})));
  EXPECT_EQ(set.polygons()[0].outer.vertices.size(), 4u);
  EXPECT_DOUBLE_EQ(set.Area(), 1.0);
}

TEST(SafeSetTest, CopyAndMove) {
  const SafeSet corridor = SafeSet::Corridor();
  SafeSet copy = corridor;
  EXPECT_EQ(copy.ToWkt(), corridor.ToWkt());
  SafeSet moved = std::move(copy);
  EXPECT_DOUBLE_EQ(moved.Area(), 160.0);
  SafeSet assigned = SquareWithHole();
  assigned = moved;
  EXPECT_DOUBLE_EQ(assigned.Area(), 160.0);
  EXPECT_EQ(assigned.Locate({3, -1}), Location::kInside);  // corridor pocket, not the square
}

// ----------------------------------------------------------------------------
// Sampling.

TEST(SamplingTest, MonteCarloAreaMatches) {
  // Independent of the samplers: Locate on std uniform points estimates
  // area / box area = 160 / 256.
  const SafeSet corridor = SafeSet::Corridor();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-8.0, 8.0);
  const int n = 40000;
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const double x = u(rng);
    const double y = u(rng);
    inside += corridor.ContainsInterior({x, y});
  }
  const double p = 160.0 / 256.0;
  EXPECT_NEAR(static_cast<double>(inside) / n, p, 4 * std::sqrt(p * (1 - p) / n));
}

TEST(SamplingTest, SampleInsideIsUniformOverTheSet) {
  const SafeSet corridor = SafeSet::Corridor();
  std::mt19937_64 rng(42);
  const int n = 40000;
  const std::vector<Point2> samples = corridor.SampleInside(n, CorridorScenario::WorldBox(), rng);
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n));
  int top_band = 0;      // [-8, 8] x [4, 8]: 64 of 160
  int right_pocket = 0;  // [2, 4] x [-4, 0]: 8 of 160
  for (const Point2& p : samples) {
    ASSERT_EQ(corridor.Locate(p), Location::kInside) << p.transpose();
    top_band += p.y() > 4;
    right_pocket += p.x() > 2 && p.x() < 4 && p.y() > -4 && p.y() < 0;
  }
  auto expect_fraction = [&](int count, double p) {
    EXPECT_NEAR(static_cast<double>(count) / n, p, 4 * std::sqrt(p * (1 - p) / n));
  };
  expect_fraction(top_band, 64.0 / 160.0);
  expect_fraction(right_pocket, 8.0 / 160.0);
}

TEST(SamplingTest, SampleOutsideIsUniformOverTheComplement) {
  // Within the world box the complement is the obstacle (96); its stem
  // [-2, 2] x [-8, 0] is 32 of it.
  const SafeSet corridor = SafeSet::Corridor();
  std::mt19937_64 rng(3);
  const int n = 30000;
  const std::vector<Point2> samples = corridor.SampleOutside(n, CorridorScenario::WorldBox(), rng);
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(n));
  int stem = 0;
  for (const Point2& p : samples) {
    ASSERT_EQ(corridor.Locate(p), Location::kOutside) << p.transpose();
    stem += p.y() < 0 && std::abs(p.x()) < 2;
  }
  const double p = 32.0 / 96.0;
  EXPECT_NEAR(static_cast<double>(stem) / n, p, 4 * std::sqrt(p * (1 - p) / n));
}

TEST(SamplingTest, DeterministicForAGivenRng) {
  const SafeSet corridor = SafeSet::Corridor();
  std::mt19937_64 a(11);
  std::mt19937_64 b(11);
  const Box box = CorridorScenario::WorldBox();
  EXPECT_EQ(corridor.SampleInside(500, box, a), corridor.SampleInside(500, box, b));
  EXPECT_EQ(corridor.SampleOutside(500, box, a), corridor.SampleOutside(500, box, b));
  EXPECT_TRUE(corridor.SampleInside(0, box, a).empty());
}

TEST(SamplingTest, BoxMissingTheSetIsAnError) {
  const SafeSet corridor = SafeSet::Corridor();
  std::mt19937_64 rng(1);
  EXPECT_GEOMETRY_ERROR(corridor.SampleInside(1, Box{{20, 20}, {30, 30}}, rng), ExitCode::kDataError,
                        "corridor: SampleInside", "no point found");
  EXPECT_THROW(corridor.SampleInside(1, Box{{1, 1}, {0, 0}}, rng), std::invalid_argument);
}

TEST(SamplingTest, SampleBoundaryEvenlyByArcLength) {
  const SafeSet corridor = SafeSet::Corridor();
  // Perimeter 120: one sample per metre of boundary, from vertex 0 onwards.
  const std::vector<Point2> samples = corridor.SampleBoundary(120);
  ASSERT_EQ(samples.size(), 120u);
  EXPECT_EQ(samples[0], Point2(-8, -8));
  EXPECT_EQ(samples[3], Point2(-5, -8));
  EXPECT_EQ(samples[6], Point2(-2, -8));    // a vertex
  EXPECT_EQ(samples[7], Point2(-2, -7));    // turned the corner
  EXPECT_EQ(samples[119], Point2(-8, -7));  // 1 before closing the ring
  for (const Point2& p : samples) EXPECT_EQ(corridor.Locate(p), Location::kOnBoundary);
  EXPECT_TRUE(corridor.SampleBoundary(0).empty());
}

TEST(SamplingTest, SampleBoundaryCoversHoles) {
  const SafeSet set = SquareWithHole();  // perimeter 48: outer 40, hole 8
  const std::vector<Point2> samples = set.SampleBoundary(48);
  int on_hole = 0;
  for (const Point2& p : samples) {
    EXPECT_NEAR(set.DistanceToBoundary(p), 0.0, 1e-12);
    on_hole += p.x() >= 2 && p.x() <= 4 && p.y() >= 2 && p.y() <= 4;
  }
  EXPECT_EQ(on_hole, 8);
}

// ----------------------------------------------------------------------------
// Validation: every violation is a kDataError naming the ring at fault.

constexpr auto kData = ExitCode::kDataError;

TEST(ValidationTest, SelfIntersectingBowTie) {
  // Edge 0 (0,0)-(2,2) crosses edge 2 (2,0)-(0,2) at (1, 1).
  const Ring bow_tie = MakeRing({{0, 0}, {2, 2}, {2, 0}, {0, 2}});
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(bow_tie)), kData,
                        "test: polygon 0, outer ring: ring is self-intersecting (edges 0 and 2 cross)");
}

TEST(ValidationTest, SelfIntersectingHoleIsNamed) {
  const Ring bow_tie = MakeRing({{2, 2}, {4, 4}, {4, 2}, {2, 4}});
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(6, 6, 7, 7), bow_tie})), kData,
                        "test: polygon 0, hole 1: ring is self-intersecting (edges 0 and 2 cross)");
}

TEST(ValidationTest, RingDoublingBack) {
  const Ring spike = MakeRing({{0, 0}, {2, 0}, {1, 0}, {1, 1}});
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(spike)), kData, "self-intersecting", "edges 0 and 1 overlap",
                        "doubles back at vertex 1");
}

TEST(ValidationTest, RingTouchingItself) {
  // Vertex 3 lies on edge 0: a pinched ring is not simple.
  const Ring pinched = MakeRing({{0, 0}, {4, 0}, {4, 4}, {2, 0}, {0, 4}});
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(pinched)), kData, "self-intersecting", "edges 0 and 2 touch");
}

TEST(ValidationTest, TooFewDistinctVertices) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({{0, 0}, {1, 1}}))), kData,
                        "polygon 0, outer ring: ring has 2 distinct vertices; at least 3");
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({{0, 0}, {1, 1}, {0, 0}, {1, 1}}))), kData, "2 distinct vertices");
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({}))), kData, "0 distinct vertices");
}

TEST(ValidationTest, ZeroArea) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({{0, 0}, {1, 0}, {3, 0}}))), kData,
                        "polygon 0, outer ring: ring has zero area");
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {MakeRing({{1, 1}, {2, 2}, {3, 3}})})), kData,
                        "polygon 0, hole 0: ring has zero area");
}

TEST(ValidationTest, RepeatedVertex) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({{0, 0}, {1, 0}, {1, 0}, {1, 1}}))), kData,
                        "polygon 0, outer ring: vertices 1 and 2 coincide");
}

TEST(ValidationTest, NonFiniteCoordinate) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(MakeRing({{0, 0}, {1, 0}, {nan, 1}}))), kData,
                        "test: polygon 0, outer ring: vertex 2 has a non-finite coordinate");
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {MakeRing({{1, 1}, {2, inf}, {1, 2}})})), kData,
                        "polygon 0, hole 0: vertex 1 has a non-finite coordinate (2, inf)");
}

TEST(ValidationTest, HoleOutsideOuterRing) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(20, 20, 22, 22)})), kData,
                        "test: polygon 0, hole 0: hole is not inside the outer ring");
}

TEST(ValidationTest, HoleCrossingOrTouchingOuterRing) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(8, 2, 12, 4)})), kData,
                        "polygon 0, hole 0: hole is not strictly inside the outer ring");
  // Touching the outer ring at a single point is not "strictly inside" either.
  const Ring touching = MakeRing({{0, 5}, {2, 4}, {2, 6}});
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {touching})), kData,
                        "polygon 0, hole 0: hole is not strictly inside the outer ring");
}

TEST(ValidationTest, OverlappingHoles) {
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(2, 2, 5, 5), Rect(4, 4, 7, 7)})), kData,
                        "test: polygon 0, hole 1: hole meets hole 0", "holes must be disjoint");
  // Nested holes: no edges meet, one lies inside the other.
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(2, 2, 8, 8), Rect(4, 4, 6, 6)})), kData,
                        "polygon 0, hole 1: hole overlaps hole 0");
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 10, 10), {Rect(4, 4, 6, 6), Rect(2, 2, 8, 8)})), kData,
                        "polygon 0, hole 1: hole overlaps hole 0");
}

TEST(ValidationTest, OverlappingPolygons) {
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons({Polygon(Rect(0, 0, 2, 2)), Polygon(Rect(1, 1, 3, 3))}, "test"), kData,
                        "test: polygon 1: touches or overlaps polygon 0", "polygons must be disjoint");
  // Sharing an edge counts as touching.
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons({Polygon(Rect(0, 0, 1, 1)), Polygon(Rect(1, 0, 2, 1))}, "test"), kData,
                        "polygon 1: touches or overlaps polygon 0");
  // Nested without touching, in either order.
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons({Polygon(Rect(0, 0, 10, 10)), Polygon(Rect(2, 2, 3, 3))}, "test"), kData,
                        "polygon 1: overlaps polygon 0");
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons({Polygon(Rect(2, 2, 3, 3)), Polygon(Rect(0, 0, 10, 10))}, "test"), kData,
                        "polygon 1: overlaps polygon 0");
}

// Before: CheckNesting tested every pair of rings (80,000 squares: 9.6 to
// 19 s); an R-tree of the ring boxes gives the candidates (0.5 s for the
// whole certify run). The same first failure, in the same loop order: the
// island planted last in polygon 0, and holes nested among many.
TEST(ValidationTest, NestingIsCheckedWithoutAllPairs) {
  std::vector<PolygonWithHoles> squares;
  for (int i = 0; i < 400; ++i)
    for (int j = 0; j < 200; ++j) squares.push_back(Polygon(Rect(i, j, i + 0.5, j + 0.5)));
  // Scaling, not wall time (a sanitized or loaded run is several times
  // slower): a quarter of the squares in the same process; all pairs would
  // take 16 times as long for four times the rings, the R-tree about 4.5.
  const std::vector<PolygonWithHoles> quarter(squares.begin(), squares.begin() + 20000);
  const auto seconds = [](const std::vector<PolygonWithHoles>& set, size_t want) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(SafeSet::FromPolygons(set, "squares").polygons().size(), want);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double t_quarter = seconds(quarter, 20000u), t_all = seconds(squares, 80000u);
  EXPECT_LT(t_all, 9 * t_quarter + 0.25) << t_all << " s for 80,000 squares, " << t_quarter << " s for 20,000";
  squares.push_back(Polygon(Rect(0.1, 0.1, 0.2, 0.2)));
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons(squares, "squares"), kData,
                        "squares: polygon 80000: overlaps polygon 0 (one lies inside the other)");
  std::vector<Ring> holes;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) holes.push_back(Rect(1 + i, 1 + j, 1.5 + i, 1.5 + j));
  EXPECT_NO_THROW(FromOne(Polygon(Rect(0, 0, 102, 102), holes)));
  holes.insert(holes.begin() + 5000, Rect(50.1, 50.1, 50.2, 50.2));  // inside hole 49 * 100 + 49
  EXPECT_GEOMETRY_ERROR(FromOne(Polygon(Rect(0, 0, 102, 102), holes)), kData,
                        "test: polygon 0, hole 5000: hole overlaps hole 4949 (one lies inside the other)");
}

// Issue 28: an occupancy map's free space is one outer ring of thousands of
// vertices around tens of thousands of holes; every hole against the whole
// outer ring was quadratic (a 1 MB map with a comb-shaped border: 10 s of
// bounded_side_2). A square [0, n]^2 with a comb of `teeth` teeth below it
// around n^2 / 32 holes: n = 500 with 500 teeth, n = 1000 with 2000 (4 x the
// holes, 4 x the ring): all pairs take 16 times as long, the ring's edge
// index about 4.5. And the answers are the same: a hole in a tooth is
// inside, one in the gap between two teeth is refused.
TEST(ValidationTest, HolesAreLocatedInALongOuterRingWithoutAllPairs) {
  const auto comb = [](int n, int teeth, std::vector<Ring> holes) {
    std::vector<Point2> v;
    const double w = static_cast<double>(n) / teeth;
    for (int i = 0; i < teeth; ++i)
      for (const auto& [x, y] :
           std::vector<std::pair<double, double>>{{i * w, 0}, {i * w, -1}, {(i + 0.5) * w, -1}, {(i + 0.5) * w, 0}})
        v.emplace_back(x, y);
    v.emplace_back(n, 0);
    v.emplace_back(n, n);
    v.emplace_back(0, n);
    return Polygon(Ring{v}, std::move(holes));
  };
  const auto holes = [](int n) {
    std::vector<Ring> h;
    for (int i = 0; i < n / 4; ++i)
      for (int j = 0; j < n / 8; ++j) h.push_back(Rect(1 + 4 * i, 1 + 8 * j, 1.5 + 4 * i, 1.5 + 8 * j));
    return h;
  };
  const auto seconds = [&](int n, int teeth) {
    const PolygonWithHoles polygon = comb(n, teeth, holes(n));
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(FromOne(polygon).polygons()[0].holes.size(), static_cast<size_t>((n / 4) * (n / 8)));
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const double t_small = seconds(500, 500), t_large = seconds(1000, 2000);
  EXPECT_LT(t_large, 9 * t_small + 0.25) << t_large << " s for n = 1000, " << t_small << " s for n = 500";
  std::vector<Ring> h = holes(200);
  h.push_back(Rect(10.1, -0.9, 10.4, -0.5));  // inside tooth 10
  EXPECT_NO_THROW(FromOne(comb(200, 200, h)));
  h.push_back(Rect(20.6, -0.9, 20.9, -0.5));  // in the gap after tooth 20: outside
  EXPECT_GEOMETRY_ERROR(FromOne(comb(200, 200, h)), kData,
                        "test: polygon 0, hole " + std::to_string(h.size() - 1) +
                            ": hole is not inside the outer ring (its vertex 0 (20.6, -0.9) lies outside it)");
}

TEST(ValidationTest, ErrorsNameTheLaterPolygon) {
  EXPECT_GEOMETRY_ERROR(
      SafeSet::FromPolygons({Polygon(Rect(0, 0, 1, 1)), Polygon(MakeRing({{5, 5}, {7, 7}, {7, 5}, {5, 7}}))},
                            "multi.wkt"),
      kData, "multi.wkt: polygon 1, outer ring: ring is self-intersecting");
}

TEST(ValidationTest, NoPolygons) {
  EXPECT_GEOMETRY_ERROR(SafeSet::FromPolygons({}, "empty"), kData, "empty: no polygons");
}

}  // namespace
}  // namespace diffeocert::geometry
