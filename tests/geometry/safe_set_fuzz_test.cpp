// Random edits of valid WKT / GeoJSON: either a valid safe set or a one-line
// diffeocert::Error with ExitCode::kDataError, never a crash.
#include <gtest/gtest.h>

#include <boost/multiprecision/cpp_int.hpp>
#include <random>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>

namespace diffeocert::geometry {
namespace {

void Fuzz(const std::string& good, bool geojson, uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::string alphabet = "()[]{},.:\"-+e0123456789 POLYGONMULTIypecoordinatesnaNinf";
  for (int trial = 0; trial < 300; ++trial) {
    std::string text = good;
    for (int f = 0; f < 1 + trial % 3; ++f)
      text[std::uniform_int_distribution<size_t>(0, text.size() - 1)(rng)] =
          alphabet[std::uniform_int_distribution<size_t>(0, alphabet.size() - 1)(rng)];
    try {
      const SafeSet s = geojson ? SafeSet::ParseGeoJson(text, "fuzz") : SafeSet::ParseWkt(text, "fuzz");
      EXPECT_GT(s.Area(), 0.0) << text;  // whatever parses is a valid set
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError) << text;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << text;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "unexpected exception for " << text << ": " << e.what();
    }
  }
}

// Found by the WKT fuzzer (fuzz/corpus/wkt_fuzzer/far_thin_spike.wkt): a
// spike to x = -6.1e201 whose two edges are ~1e-201 apart near the rest of the
// ring. Its area is ~20 while the shoelace's products are ~1e202: in double
// they cancelled to <= 0. Against the shoelace in Boost's exact rationals
// (not CGAL's, which the library uses).
TEST(SafeSetFuzzTest, AreaOfAFarThinSpikeIsExact) {
  const std::vector<std::pair<double, double>> v = {{-8, -8}, {-1, -4}, {-61e200, 4}, {2, -4},
                                                    {4, -4},  {49, 4},  {6, -4}};
  const SafeSet s = SafeSet::ParseWkt("POLYGON ((-8 -8, -1  -4, -61e200 4, 2 -4, 4 -4, 49 4, 6 -4, -8 -8))", "spike");
  using boost::multiprecision::cpp_rational;
  cpp_rational twice = 0;
  for (size_t k = 0; k < v.size(); ++k) {
    const auto& [x0, y0] = v[k];
    const auto& [x1, y1] = v[(k + 1) % v.size()];
    twice += cpp_rational(x0) * cpp_rational(y1) - cpp_rational(x1) * cpp_rational(y0);
  }
  const double want = std::abs(static_cast<double>(twice / 2));
  EXPECT_GT(want, 1.0);
  EXPECT_NEAR(s.Area(), want, 1e-12 * want);
}

TEST(SafeSetFuzzTest, EditedWktNeverCrashes) {
  Fuzz("MULTIPOLYGON(((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 1 2, 2 2, 2 1, 1 1)), ((5 5, 6 5, 6 6, 5 5)))", false, 3);
}

TEST(SafeSetFuzzTest, EditedGeoJsonNeverCrashes) {
  Fuzz(
      "{\"type\": \"Polygon\", \"coordinates\": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], "
      "[[1, 1], [1, 2], [2, 2], [2, 1], [1, 1]]]}",
      true, 4);
}

}  // namespace
}  // namespace diffeocert::geometry
