// GeoJSON safe sets: Polygon, MultiPolygon, Feature, FeatureCollection.
#include "fuzz/fuzz_support.h"
#include <diffeocert/geometry/safe_set.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const geometry::SafeSet set = geometry::SafeSet::ParseGeoJson(fuzz::AsString(data, size), "fuzz.geojson");
    if (!(set.Area() > 0)) std::abort();
    (void)set.ToWkt();
  });
  return 0;
}
