// src/directed_decimal.h against exact rational arithmetic (Boost's cpp_int):
// the printed decimal, read as an exact fraction, is >= the double's exact
// value for kUp and <= it for kDown, and no farther from it than one unit of
// the last printed digit.
#include <diffeocert/src/directed_decimal.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include "tests/support/exact_decimal.h"

namespace diffeocert {
namespace {

using testing::Compare;
using testing::Exact;
using testing::OfDecimal;
using testing::OfDouble;
using testing::Pow;

void ExpectSafe(double v, int significant) {
  const Exact exact = OfDouble(v);
  const std::string up = FormatRounded(v, Rounding::kUp, significant);
  const std::string down = FormatRounded(v, Rounding::kDown, significant);
  EXPECT_GE(Compare(OfDecimal(up), exact), 0) << v << " up at " << significant << ": " << up;
  EXPECT_LE(Compare(OfDecimal(down), exact), 0) << v << " down at " << significant << ": " << down;
  const std::string up_exact = FormatRoundedExact(v, Rounding::kUp);
  const std::string down_exact = FormatRoundedExact(v, Rounding::kDown);
  EXPECT_GE(Compare(OfDecimal(up_exact), exact), 0) << v << ": " << up_exact;
  EXPECT_LE(Compare(OfDecimal(down_exact), exact), 0) << v << ": " << down_exact;
  EXPECT_EQ(std::strtod(up_exact.c_str(), nullptr), v) << up_exact;  // still the same double
  EXPECT_EQ(std::strtod(down_exact.c_str(), nullptr), v) << down_exact;
}

TEST(DirectedDecimalTest, TheReviewedBoundsRoundTheSafeWay) {
  // Issue 28: kappa <= 1059 for 1059.45, sigma_min >= 0.2961 for 0.296072.
  EXPECT_EQ(FormatRounded(1059.4522862534157, Rounding::kUp, 4), "1060");
  EXPECT_EQ(FormatRounded(1059.4522862534157, Rounding::kDown, 4), "1059");
  EXPECT_EQ(FormatRounded(0.29607150737475985, Rounding::kDown, 4), "0.296");
  EXPECT_EQ(FormatRounded(0.29607150737475985, Rounding::kUp, 4), "0.2961");
  EXPECT_EQ(FormatRounded(0.509397, Rounding::kDown, 4), "0.5093");
  EXPECT_EQ(FormatRounded(-1.1396242085041818e-12, Rounding::kDown, 3), "-1.14e-12");
  EXPECT_EQ(FormatRounded(-1.1396242085041818e-12, Rounding::kUp, 3), "-1.13e-12");
  EXPECT_EQ(FormatRounded(999.95, Rounding::kUp, 4), "1000");  // a carry past the leading digit
  EXPECT_EQ(FormatRounded(99999.5, Rounding::kUp, 4), "1e+05");
  EXPECT_EQ(FormatRounded(0.00049, Rounding::kDown, 2), "4.8e-04");  // 0.00049 is 4.8999...e-4
  EXPECT_EQ(FormatRounded(-0.0, Rounding::kDown, 4), "0");
  EXPECT_EQ(FormatRounded(NAN, Rounding::kUp, 4), "nan");
  EXPECT_EQ(FormatRounded(-INFINITY, Rounding::kUp, 4), "-inf");
}

TEST(DirectedDecimalTest, ExactDecimalsStayPutAndNearestTiesGoToEven) {
  for (const double v : {0.5, 160.0, 0.25, 1024.0, -3.0, 61500.0}) {
    EXPECT_EQ(FormatRounded(v, Rounding::kUp, 4), FormatRounded(v, Rounding::kDown, 4)) << v;
    EXPECT_EQ(FormatRounded(v, Rounding::kUp, 4), FormatRounded(v, Rounding::kNearest, 4)) << v;
  }
  EXPECT_EQ(FormatRounded(0.125, Rounding::kNearest, 2), "0.12");  // an exact tie
  EXPECT_EQ(FormatRounded(0.375, Rounding::kNearest, 2), "0.38");
  EXPECT_EQ(FormatRounded(61533.2, Rounding::kNearest, 3), "61500");
  EXPECT_EQ(FormatRounded(1512641.968, Rounding::kNearest, 3), "1.51e+06");
}

TEST(DirectedDecimalTest, ZeroPointOnePlusZeroPointTwo) {
  // 0.1 + 0.2 = 0.3000000000000000444089...: its shortest text "0.30000000000000004" lies below it.
  const double v = 0.1 + 0.2;
  EXPECT_LT(Compare(OfDecimal("0.30000000000000004"), OfDouble(v)), 0);
  EXPECT_EQ(FormatRoundedExact(v, Rounding::kUp), "0.30000000000000005");
  EXPECT_EQ(FormatRoundedExact(v, Rounding::kDown), "0.30000000000000004");
  EXPECT_EQ(FormatRoundedExact(v, Rounding::kNearest), "0.30000000000000004");
  EXPECT_EQ(FormatRounded(v, Rounding::kUp, 4), "0.3001");
  EXPECT_EQ(FormatRounded(v, Rounding::kDown, 4), "0.3");
  ExpectSafe(v, 17);
}

TEST(DirectedDecimalTest, JustAboveAndBelowDecimalBoundaries) {
  // The double nearest a short decimal is on one side of it; its neighbours on both.
  for (const char* text : {"0.2961", "0.5094", "1059", "2.4433", "0.1", "0.3", "95.04", "1e-12", "123456789", "0.001",
                           "99999.5", "7.5e-06"}) {
    const double d = std::stod(text);
    for (const double v : {d, std::nextafter(d, INFINITY), std::nextafter(d, -INFINITY), -d}) {
      for (int n = 1; n <= 20; ++n) ExpectSafe(v, n);
      const Exact exact = OfDouble(v), decimal = OfDecimal(text);
      const int side = Compare(decimal, exact);  // where the short decimal lies
      if (v > 0 && side < 0 && std::string(text) == "0.2961") {
        EXPECT_EQ(FormatRounded(v, Rounding::kUp, 4), "0.2962") << v;  // above 0.2961 exactly: up is 0.2962
      }
      if (v > 0 && side > 0 && std::string(text) == "0.2961") {
        EXPECT_EQ(FormatRounded(v, Rounding::kDown, 4), "0.296") << v;  // below 0.2961 exactly: down is 0.2960
      }
    }
  }
}

TEST(DirectedDecimalTest, RandomDoublesAcrossMagnitudes) {
  std::mt19937_64 rng(28);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  std::uniform_int_distribution<int> exponent(-30, 30), digits(1, 20);
  for (int k = 0; k < 3000; ++k) {
    const double v = (k % 2 ? -1 : 1) * mantissa(rng) * std::pow(10.0, exponent(rng));
    const int n = digits(rng);
    ExpectSafe(v, n);
    // Tight: up - down is at most one unit of the n-th significant digit, exactly.
    const std::string up = FormatRounded(v, Rounding::kUp, n), down = FormatRounded(v, Rounding::kDown, n);
    int lead = static_cast<int>(std::floor(std::log10(std::fabs(v))));  // 10^lead <= |v| < 10^(lead+1), exactly:
    while (Compare(OfDecimal("1e" + std::to_string(lead)), OfDouble(std::fabs(v))) > 0) --lead;
    while (Compare(OfDecimal("1e" + std::to_string(lead + 1)), OfDouble(std::fabs(v))) <= 0) ++lead;
    Exact gap = OfDecimal(up), d = OfDecimal(down);
    const int e10 = std::min(gap.e10, d.e10);
    gap.num = gap.num * Pow(10, gap.e10 - e10) - d.num * Pow(10, d.e10 - e10);
    gap.e10 = e10;
    EXPECT_LE(Compare(gap, OfDecimal("1e" + std::to_string(lead - n + 1))), 0)
        << v << " " << n << " " << up << " " << down;
  }
  // Subnormals and the extremes.
  for (const double v : {4.9406564584124654e-324, 2.2250738585072014e-308, 1.7976931348623157e308})
    for (int n : {1, 4, 17}) ExpectSafe(v, n);
}

TEST(DirectedDecimalTest, FixedDecimalsForPercentages) {
  // 0.9503770785600035 proved coverage: 95.03% as a lower bound, 95.04% as an upper one.
  EXPECT_EQ(FormatRoundedFixed(0.9503770785600035, Rounding::kDown, 2, 2), "95.03");
  EXPECT_EQ(FormatRoundedFixed(0.9503770785600035, Rounding::kUp, 2, 2), "95.04");
  EXPECT_EQ(FormatRoundedFixed(0.95, Rounding::kNearest, 2, 2), "95.00");  // 0.95 * 100 is not 95 in doubles
  EXPECT_EQ(FormatRoundedFixed(0.95, Rounding::kUp, 2, 2), "95.00");       // 0.95 is 0.9499999...: up is exactly 95.00
  EXPECT_EQ(FormatRoundedFixed(0.95, Rounding::kDown, 2, 2), "94.99");
  EXPECT_EQ(FormatRoundedFixed(0.00001, Rounding::kUp, 2, 2), "0.01");
  EXPECT_EQ(FormatRoundedFixed(0.00001, Rounding::kDown, 2, 2), "0.00");
  EXPECT_EQ(FormatRoundedFixed(-0.00001, Rounding::kUp, 2, 2), "0.00");  // never "-0.00"
  EXPECT_EQ(FormatRoundedFixed(0.99999, Rounding::kUp, 2, 2), "100.00");
}

}  // namespace
}  // namespace diffeocert
