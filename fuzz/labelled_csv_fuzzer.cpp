// Labelled data sets (--data, train --data): CSV x,y,label[,cost].
#include "fuzz/fuzz_support.h"
#include <diffeocert/src/labelled_data.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const LabelledData d = ParseLabelledCsv(fuzz::AsString(data, size), "fuzz.csv");
    d.CheckConsistent();
    if (d.size() == 0 || !d.points.allFinite()) std::abort();
  });
  return 0;
}
