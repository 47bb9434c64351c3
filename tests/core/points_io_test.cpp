#include "src/points_io.h"

#include <gtest/gtest.h>

#include "src/error.h"

namespace diffeocert {
namespace {

TEST(PointsIoTest, JsonAndCsvGiveTheSamePoints) {
  const PointBatch a = ParsePoints("{\"points\": [[0.5, 0.25], [1, -2]]}", "p.json", 2);
  const PointBatch b = ParsePoints("x,y\n0.5,0.25\n1,-2\n", "p.csv", 2);
  ASSERT_EQ(a.cols(), 2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a(1, 1), -2.0);
}

TEST(PointsIoTest, BadRowsNameTheLine) {
  try {
    ParsePoints("0.5,0.25\n1,abc\n", "p.csv", 2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("p.csv: line 2"), std::string::npos) << e.what();
  }
  try {
    ParsePoints("{\"points\": [[0.5, 0.25], [1]]}", "p.json", 2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("points[1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace diffeocert
