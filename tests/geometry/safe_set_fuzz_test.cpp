// Random edits of valid WKT / GeoJSON: either a valid safe set or a one-line
// diffeocert::Error with ExitCode::kDataError, never a crash.
#include <gtest/gtest.h>

#include <random>

#include "geometry/safe_set.h"
#include "src/error.h"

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

TEST(SafeSetFuzzTest, EditedWktNeverCrashes) {
  Fuzz("MULTIPOLYGON(((0 0, 4 0, 4 4, 0 4, 0 0), (1 1, 1 2, 2 2, 2 1, 1 1)), ((5 5, 6 5, 6 6, 5 5)))", false, 3);
}

TEST(SafeSetFuzzTest, EditedGeoJsonNeverCrashes) {
  Fuzz("{\"type\": \"Polygon\", \"coordinates\": [[[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], "
       "[[1, 1], [1, 2], [2, 2], [2, 1], [1, 1]]]}",
       true, 4);
}

}  // namespace
}  // namespace diffeocert::geometry
