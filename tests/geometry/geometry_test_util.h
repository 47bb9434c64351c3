// Shared helpers of the geometry tests.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>

namespace diffeocert::geometry::testing {

inline Ring MakeRing(std::vector<Point2> vertices) { return Ring{std::move(vertices)}; }

// Axis-aligned rectangle [x0, x1] x [y0, y1], counter-clockwise from (x0, y0).
inline Ring Rect(double x0, double y0, double x1, double y1) {
  return MakeRing({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

inline PolygonWithHoles Polygon(Ring outer, std::vector<Ring> holes = {}) {
  return PolygonWithHoles{std::move(outer), std::move(holes)};
}

// Error expectations come from the shared test-support library.
using ::diffeocert::testing::ExpectError;

}  // namespace diffeocert::geometry::testing

#define EXPECT_GEOMETRY_ERROR(statement, code, ...) EXPECT_DC_ERROR(statement, code, __VA_ARGS__)
