// Shared helpers of the geometry tests.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "geometry/safe_set.h"
#include "src/error.h"

namespace diffeocert::geometry::testing {

inline Ring MakeRing(std::vector<Point2> vertices) { return Ring{std::move(vertices)}; }

// Axis-aligned rectangle [x0, x1] x [y0, y1], counter-clockwise from (x0, y0).
inline Ring Rect(double x0, double y0, double x1, double y1) {
  return MakeRing({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

inline PolygonWithHoles Polygon(Ring outer, std::vector<Ring> holes = {}) {
  return PolygonWithHoles{std::move(outer), std::move(holes)};
}

// Expects `f` to throw diffeocert::Error with `code` and a one-line message
// that contains every string of `parts`.
inline void ExpectError(const std::function<void()>& f, ExitCode code,
                        const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no diffeocert::Error was thrown";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(static_cast<int>(e.code()), static_cast<int>(code)) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "not one line: " << message;
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos)
          << "message: " << message << "\nlacks:   " << part;
    }
  }
}

}  // namespace diffeocert::geometry::testing

#define EXPECT_GEOMETRY_ERROR(statement, code, ...)                                        \
  do {                                                                                     \
    SCOPED_TRACE(#statement);                                                              \
    ::diffeocert::geometry::testing::ExpectError([&] { statement; }, code, {__VA_ARGS__}); \
  } while (0)
