// WKT safe sets: syntax, then validation (simple rings, orientation, holes).
#include "fuzz/fuzz_support.h"
#include <diffeocert/geometry/safe_set.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const geometry::SafeSet set = geometry::SafeSet::ParseWkt(fuzz::AsString(data, size), "fuzz.wkt");
    if (!(set.Area() > 0)) std::abort();  // whatever parses is a valid set
    (void)set.ToWkt();
  });
  return 0;
}
