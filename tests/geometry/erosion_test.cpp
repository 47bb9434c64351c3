// The safe set eroded by a disk robot's radius lies inside the exact erosion:
// every vertex and densely sampled edge point of the inset keeps distance >=
// rho from the original set's boundary (SafeSet::DistanceToBoundary, an
// independent computation) and lies inside the original set.
#include <gtest/gtest.h>

#include <cmath>

#include <diffeocert/geometry/erosion.h>
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

// Checks the inset against the original set; returns the smallest distance seen.
double CheckInside(const SafeSet& original, const SafeSet& inset, double rho) {
  double smallest = INFINITY;
  int points = 0;
  for (const BoundaryEdge& e : inset.BoundaryEdges()) {
    const int n = 200;
    for (int k = 0; k <= n; ++k) {
      const Point2 p = e.a + (e.b - e.a) * (static_cast<double>(k) / n);
      EXPECT_EQ(original.Locate(p), Location::kInside) << p.transpose();
      const double d = original.DistanceToBoundary(p);
      EXPECT_GE(d, rho) << "at (" << p.x() << ", " << p.y() << ")";
      smallest = std::min(smallest, d);
      ++points;
    }
  }
  EXPECT_GE(points, 800);  // 201 points on each edge
  return smallest;
}

TEST(ErosionTest, SquareShrinksByTheFootprintsExtent) {
  const SafeSet square = SafeSet::ParseWkt("POLYGON((0 0, 10 0, 10 10, 0 10, 0 0))", "square");
  const Erosion e = ErodeSafeSet(square, 1.0);
  // The 32-gon's vertex lies at 1 / cos(pi / 32) = 1.004838 on the axes: the
  // inset is the square [R, 10 - R]^2 with R just above that.
  const double R = 1.0 / std::cos(M_PI / 32);
  EXPECT_LT(e.set.Area(), (10 - 2 * R) * (10 - 2 * R));
  EXPECT_GT(e.set.Area(), (10 - 2 * R * (1 + 1e-6)) * (10 - 2 * R * (1 + 1e-6)));
  const double d = CheckInside(square, e.set, 1.0);
  EXPECT_LT(d, 1.01);  // tight: the corners of the inset are near 1 from the walls
  EXPECT_GT(e.margin, 0);
  EXPECT_LT(e.margin, 1e-12);
}

TEST(ErosionTest, ReflexCornersAndHolesKeepTheRadius) {
  // An L-shaped room with a pillar: the reflex corner (4, 4) is where a mitred
  // inset would come closer than rho; the pillar's corners too.
  const SafeSet room = SafeSet::ParseWkt(
      "POLYGON((0 0, 12 0, 12 4, 4 4, 4 10, 0 10, 0 0), (1.5 1.5, 2.5 1.5, 2.5 2.5, 1.5 2.5, 1.5 1.5))", "room");
  for (double rho : {0.25, 0.5}) {
    const Erosion e = ErodeSafeSet(room, rho);
    CheckInside(room, e.set, rho);
    // The reflex corner: the exact erosion's boundary there is the arc of radius
    // rho around (4, 4); the inset keeps at least that.
    double nearest = INFINITY;
    for (const BoundaryEdge& b : e.set.BoundaryEdges()) nearest = std::min(nearest, (b.a - Point2(4, 4)).norm());
    EXPECT_GE(nearest, rho);
    EXPECT_LT(nearest, rho * 1.01);
    // The area of the exact erosion is an upper bound; the inset loses little of it.
    EXPECT_LT(e.set.Area(), room.Area());
    EXPECT_GT(e.set.Area(), room.Area() - 1.1 * room.Perimeter() * rho);
  }
}

TEST(ErosionTest, ZeroIsTheSetAndTooLargeIsAnError) {
  const SafeSet square = SafeSet::ParseWkt("POLYGON((0 0, 2 0, 2 2, 0 2, 0 0))", "square");
  EXPECT_EQ(ErodeSafeSet(square, 0).set.Area(), 4.0);
  try {
    ErodeSafeSet(square, 1.5);
    FAIL();
  } catch (const Error& err) {
    EXPECT_EQ(err.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(err.what()).find("nothing is left after eroding by the robot radius 1.5"), std::string::npos);
  }
  EXPECT_THROW(ErodeSafeSet(square, -1), Error);
}

}  // namespace
}  // namespace diffeocert::geometry
