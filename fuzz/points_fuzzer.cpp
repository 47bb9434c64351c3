// Point files of eval / inverse: CSV rows or JSON; never fewer points than rows.
#include "fuzz/fuzz_support.h"
#include <diffeocert/src/points_io.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const PointBatch p = ParsePoints(fuzz::AsString(data, size), "fuzz.csv", 2);
    if (p.rows() != 2 || !p.allFinite()) std::abort();
  });
  return 0;
}
