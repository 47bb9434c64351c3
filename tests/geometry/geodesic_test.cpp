// Geodesic distances inside a safe set: closed forms in the corridor and
// around a square hole, shared visibility graphs, the path polyline.
#include <diffeocert/geometry/geodesic.h>

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "tests/geometry/geometry_test_util.h"
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

using testing::Polygon;
using testing::Rect;

// The corridor: the box [-8, 8]^2 minus a T-shaped obstacle (stem
// [-2, 2] x [-8, 0], bar [-6, 6] x [0, 4], legs [-6, -4] and [4, 6] x [-4, 0]).
const SafeSet& Corridor() {
  static const SafeSet set = SafeSet::Corridor();
  return set;
}

TEST(GeodesicTest, ClosedFormsInTheCorridor) {
  const Point2 goal = CorridorScenario::TrainingGoal();  // (0, 6)
  const GeodesicDistance d(Corridor(), goal);
  // Straight lines in the open band above the obstacle.
  EXPECT_NEAR(d(Point2(0, 5)), 1.0, 1e-12);
  EXPECT_NEAR(d(Point2(-7, 7.5)), std::hypot(7, 1.5), 1e-12);
  EXPECT_NEAR(d(goal), 0.0, 1e-12);
  // Behind the corner (6, 4): two straight segments via the corner.
  EXPECT_NEAR(d(Point2(7, 0)), std::hypot(6, 2) + std::hypot(1, 4), 1e-12);
  EXPECT_NEAR(d(Point2(-7, -3)), std::hypot(6, 2) + std::hypot(1, 7), 1e-12);
  // The unseen goal in the right pocket: via (6, 4), (6, -4), (4, -4).
  EXPECT_NEAR(d(CorridorScenario::UnseenGoal()), std::hypot(6, 2) + 8 + 2 + std::hypot(1, 3), 1e-12);
  // Outside: infinite.
  EXPECT_TRUE(std::isinf(d(Point2(0, 2))));
  // The path is a polyline from the point to the goal of the same length.
  const std::vector<Point2> path = d.Path(Point2(3, -1));
  ASSERT_EQ(path.size(), 5u);
  EXPECT_EQ(path.front(), Point2(3, -1));
  EXPECT_EQ(path.back(), goal);
  double len = 0;
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    len += (path[i + 1] - path[i]).norm();
    EXPECT_TRUE(d.geometry().SegmentInSet(path[i], path[i + 1]));
  }
  EXPECT_NEAR(len, d(Point2(3, -1)), 1e-12);
}

TEST(GeodesicTest, SegmentChecks) {
  const SetGeometry g(Corridor());
  EXPECT_TRUE(g.SegmentInSet(Point2(-7, 7), Point2(7, 7)));
  EXPECT_FALSE(g.SegmentInSet(Point2(0, 6), Point2(7, 0)));    // through the bar
  EXPECT_TRUE(g.SegmentInSet(Point2(-6, 4), Point2(6, 4)));    // along the wall
  EXPECT_TRUE(g.SegmentInSet(Point2(-8, 4), Point2(8, 4)));    // along and beyond the wall
  EXPECT_FALSE(g.SegmentInSet(Point2(-7, 5), Point2(-5, 3)));  // clips the corner region
  EXPECT_TRUE(g.SegmentInSet(Point2(-7, 5), Point2(-5, 5)));
  EXPECT_FALSE(g.SegmentInSet(Point2(-5, 5), Point2(-5, 3)));   // into the obstacle
  EXPECT_FALSE(g.SegmentInSet(Point2(-7, -6), Point2(7, -6)));  // across the stem
  // Through the reflex corner (6, 4) diagonally from inside to inside: touches only.
  EXPECT_TRUE(g.SegmentInSet(Point2(5, 5), Point2(7, 3)));
  // Through the corner from inside into the obstacle.
  EXPECT_FALSE(g.SegmentInSet(Point2(7, 5), Point2(5, 3)));
}

TEST(GeodesicTest, SharedVisibilityGraphGivesTheSameNumbers) {
  const auto graph = std::make_shared<const VisibilityGraph>(Corridor());
  for (const Point2& goal : {CorridorScenario::TrainingGoal(), CorridorScenario::UnseenGoal(), Point2(-7, -7)}) {
    const GeodesicDistance own(Corridor(), goal), shared(graph, goal);
    for (const Point2& x : {Point2(0, 5), Point2(7, 0), Point2(-7, -3), Point2(3, -1), Point2(-5, -6)})
      EXPECT_EQ(own(x), shared(x)) << goal.transpose() << " <- " << x.transpose();
  }
  // Symmetry: d(a, b) = d(b, a).
  const Point2 a(7, -7), b(-7, -7);
  EXPECT_NEAR(GeodesicDistance(graph, a)(b), GeodesicDistance(graph, b)(a), 1e-12);
  // Over the bar: (7, -7) sees the corner (6, 4) past the right leg, then
  // along the bar's top wall to (-6, 4), and by symmetry down to (-7, -7).
  EXPECT_NEAR(GeodesicDistance(graph, b)(a), 2 * std::hypot(1, 11) + 12, 1e-12);
  const std::vector<Point2> path = GeodesicDistance(graph, b).Path(a);
  ASSERT_EQ(path.size(), 4u);
  EXPECT_EQ(path[1], Point2(6, 4));
  EXPECT_EQ(path[2], Point2(-6, 4));
}

TEST(GeodesicTest, AroundASquareHole) {
  // [0, 10]^2 with the hole [4, 6]^2: from (5, 1) to (5, 9) the shortest path
  // goes round one side through the corners (4, 4) and (4, 6) (or the mirror).
  const SafeSet set = SafeSet::FromPolygons({Polygon(Rect(0, 0, 10, 10), {Rect(4, 4, 6, 6)})}, "room");
  const GeodesicDistance d(set, Point2(5, 9));
  EXPECT_NEAR(d(Point2(5, 1)), 2 * std::hypot(1, 3) + 2, 1e-12);
  EXPECT_NEAR(d(Point2(1, 9)), 4.0, 1e-12);                   // in plain sight
  EXPECT_TRUE(std::isinf(d(Point2(5, 5))));                   // inside the hole
  EXPECT_TRUE(std::isinf(d(Point2(11, 5))));                  // outside the room
  EXPECT_NEAR(d(Point2(4, 5)), 1 + std::hypot(1, 3), 1e-12);  // on the hole's wall
}

TEST(GeodesicTest, GoalOutsideIsADataError) {
  testing::ExpectError([] { GeodesicDistance(Corridor(), Point2(0, 2)); }, ExitCode::kDataError,
                       {"corridor", "goal (0, 2)", "outside the safe set"});
}

}  // namespace
}  // namespace diffeocert::geometry
