#include <diffeocert/src/points_io.h>

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/normalization.h>

namespace diffeocert {
namespace {

using testing::ExpectError;

TEST(PointsIoTest, JsonAndCsvGiveTheSamePoints) {
  const PointBatch a = ParsePoints("{\"points\": [[0.5, 0.25], [1, -2]]}", "p.json", 2);
  const PointBatch b = ParsePoints("x,y\n0.5,0.25\n1,-2\n", "p.csv", 2);
  ASSERT_EQ(a.cols(), 2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a(1, 1), -2.0);
}

TEST(PointsIoTest, BadRowsNameTheLine) {
  ExpectError([] { ParsePoints("0.5,0.25\n1,abc\n", "p.csv", 2); }, ExitCode::kDataError, {"p.csv: line 2"});
  ExpectError([] { ParsePoints("{\"points\": [[0.5, 0.25], [1]]}", "p.json", 2); }, ExitCode::kDataError,
              {"points[1]"});
}

// Before: any non-numeric first line was dropped as a header, so "0 6" gave
// no points (exit 0) and "0.5 0.8" then two rows gave two points for three.
TEST(PointsIoTest, OnlyARecognisableHeaderIsSkipped) {
  ExpectError([] { ParsePoints("0 6\n", "<stdin>", 2); }, ExitCode::kDataError,
              {"<stdin>: line 1", "expected 2 comma-separated numbers", "\"0 6\""});
  ExpectError([] { ParsePoints("0.5 0.8\n0.1,0.2\n0.3,0.4\n", "p.csv", 2); }, ExitCode::kDataError, {"line 1"});
  ExpectError([] { ParsePoints("x,y,z\n1,2\n", "p.csv", 2); }, ExitCode::kDataError, {"line 1"});
  ExpectError([] { ParsePoints("1,2\nx,y\n", "p.csv", 2); }, ExitCode::kDataError, {"line 2"});
  ExpectError([] { ParsePoints("x,y\n", "p.csv", 2); }, ExitCode::kDataError, {"no points"});
  EXPECT_EQ(ParsePoints("# world metres\n\nx_world,\"y_world\"\n1,2\n3,4\n", "p.csv", 2).cols(), 2);
  EXPECT_EQ(ParsePoints("z1, z2\r\n1,2\r\n", "p.csv", 2).cols(), 1);
  // "nan,inf" parse as numbers, so they are not a header but bad data.
  ExpectError([] { ParsePoints("nan,inf\n1,2\n", "p.csv", 2); }, ExitCode::kDataError, {"line 1", "non-finite"});
}

TEST(PointsIoTest, EveryRowIsAPointOrAnError) {
  const PointBatch p = ParsePoints("1,2\n3,4\n5,6\n", "p.csv", 2);
  EXPECT_EQ(p.cols(), 3);
  ExpectError([] { ParsePoints("1,2,3\n", "p.csv", 2); }, ExitCode::kDataError,
              {"line 1", "expected 2 columns, got 3"});
  ExpectError([] { ParsePoints("1\n", "p.csv", 2); }, ExitCode::kDataError, {"expected 2 columns, got 1"});
  ExpectError([] { ParsePoints("1,\n", "p.csv", 2); }, ExitCode::kDataError, {"line 1"});
}

// Before: std::stod threw out_of_range for subnormals ("not a number").
TEST(PointsIoTest, SubnormalsAreNumbersAndOverflowIsNot) {
  const PointBatch p = ParsePoints("4e-320,1e-310\n", "p.csv", 2);
  EXPECT_EQ(p(0, 0), 4e-320);
  EXPECT_EQ(p(1, 0), 1e-310);
  EXPECT_EQ(std::fpclassify(p(0, 0)), FP_SUBNORMAL);
  ExpectError([] { ParsePoints("1e400,0\n", "p.csv", 2); }, ExitCode::kDataError, {"beyond the range"});
  EXPECT_EQ(ParseNumberList("4e-320", "--center")[0], 4e-320);
  ExpectError([] { ParseNumberList("nan,0", "--center"); }, ExitCode::kUsage, {"--center", "not a finite number"});
  ExpectError([] { ParseNumberList("inf,0", "--center"); }, ExitCode::kUsage, {"not a finite number"});
  ExpectError([] { ParseNumberList("1e999", "--radius"); }, ExitCode::kUsage, {"beyond the range"});
  ExpectError([] { ParseNumberList("1,", "--center"); }, ExitCode::kUsage, {"trailing comma"});
  ExpectError([] { ParseNumberList("1,,2", "--center"); }, ExitCode::kUsage, {"not a number"});
}

}  // namespace
}  // namespace diffeocert
