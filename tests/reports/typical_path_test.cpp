// How long paths take at a certificate's lambda (reports/typical_path.h):
// the disk's pair-distance law against independent closed forms and sampling,
// the certificate's fields against their formulas, the report rows.
#include <diffeocert/reports/typical_path.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "tests/reports/report_test_support.h"
#include <diffeocert/reports/markdown_report.h>

namespace diffeocert::reports {
namespace {

const double kPi = std::acos(-1.0);

TEST(TypicalPathTest, DiskPairDistanceLawMatchesItsMeanAndSampling) {
  EXPECT_EQ(DiskPairDistanceCdf(0), 0);
  EXPECT_EQ(DiskPairDistanceCdf(2), 1);
  EXPECT_NEAR(DiskPairDistanceCdf(1e-9), 0, 1e-12);
  EXPECT_NEAR(DiskPairDistanceCdf(2 - 1e-9), 1, 1e-9);
  // The mean distance of two points in the unit disk is 128 / (45 pi)
  // (a separate closed form): integral of 1 - F over [0, 2], Simpson.
  const int n = 20000;
  double mean = 0;
  for (int i = 0; i <= n; ++i) {
    const double s = 2.0 * i / n, w = i == 0 || i == n ? 1 : i % 2 ? 4 : 2;
    mean += w * (1 - DiskPairDistanceCdf(s));
  }
  mean *= 2.0 / n / 3;
  EXPECT_NEAR(mean, 128 / (45 * kPi), 1e-9);
  // The median against 400,000 sampled pairs (its standard error is ~ 0.0008).
  const double median = MedianDiskPairDistance();
  EXPECT_NEAR(DiskPairDistanceCdf(median), 0.5, 1e-15);
  EXPECT_NEAR(median, 0.8912907750, 1e-10);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  auto point = [&] {
    for (;;) {
      const double x = u(rng), y = u(rng);
      if (x * x + y * y <= 1) return std::array<double, 2>{x, y};
    }
  };
  std::vector<double> d(400000);
  for (double& v : d) {
    const auto p = point(), q = point();
    v = std::hypot(p[0] - q[0], p[1] - q[1]);
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  EXPECT_NEAR(d[d.size() / 2], median, 0.004);
}

TEST(TypicalPathTest, FieldsFollowTheirFormulas) {
  nlohmann::json c = testing::CertifiedCertificate();
  c["radius"] = 2.0;
  c["lambda"] = 0.5;
  c["world_unit"] = "m";
  c["properties"]["stability"] = {{"status", "certified"}, {"kappa", {{"lower_bound", 99.0}, {"upper_bound", 100.0}}}};
  c["properties"]["velocity"] = {{"status", "certified"}, {"upper_bound_world", 3.0}};
  const nlohmann::json t = TypicalPathJson(c);
  ASSERT_TRUE(t.is_object());
  EXPECT_DOUBLE_EQ(t["z_line_99_percent_time"].get<double>(), std::log(100.0) / 0.5);  // 9.21 s
  EXPECT_DOUBLE_EQ(t["median_pair_distance_z"].get<double>(), 2 * MedianDiskPairDistance());
  EXPECT_DOUBLE_EQ(t["finite_time_arrival_time_median_pair"].get<double>(), 2 * MedianDiskPairDistance() / 0.5);
  // A bound: at or above ln(100 kappa) / lambda, by a few ulps only.
  const double c1 = t["certified_1_percent_time"], exact = std::log(1e4) / 0.5;
  EXPECT_GE(c1, exact);
  EXPECT_LT(c1, exact * (1 + 1e-14));
  EXPECT_EQ(t["speed_bound_world"], 3.0);
  EXPECT_EQ(t["world_unit"], "m");
  // The report's key numbers name it.
  c["typical_path"] = t;
  const std::string md = RenderMarkdown(c);
  EXPECT_NE(md.find("| path time at lambda = 0.5 | 9.21 s to 99% of the way (any pair"), std::string::npos) << md;
  EXPECT_NE(md.find("every path within 1% of its start distance by 18.43 s (certified kappa)"), std::string::npos)
      << md;
  // An uncertified kappa leaves its bound out; no certified safety, no paths.
  c["properties"]["stability"]["status"] = "inconclusive";
  EXPECT_TRUE(TypicalPathJson(c)["certified_1_percent_time"].is_null());
  c["verdict"] = "violated";
  EXPECT_TRUE(TypicalPathJson(c).is_null());
  c["verdict"] = "inconclusive";
  c["safety_verdict"] = "certified";  // a gate failed, the proof holds: the times stand
  EXPECT_TRUE(TypicalPathJson(c).is_object());
  c["lambda"] = 0.0;
  EXPECT_TRUE(TypicalPathJson(c).is_null());
}

}  // namespace
}  // namespace diffeocert::reports
