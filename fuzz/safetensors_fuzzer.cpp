// safetensors: header, offsets, dtypes, values; then the BiLipNet layout and
// one evaluation of the model it describes.
#include "fuzz/fuzz_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/safetensors.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const TensorFile file = ParseSafetensors(fuzz::AsString(data, size), "fuzz.safetensors");
    BiLipNet net(BiLipNetParams::FromTensorFile(file, "fuzz.safetensors"));
    PointBatch x(net.dim(), 2), y;
    x.setConstant(0.25);
    x(0, 1) = -1.5;
    net.Evaluate(x, &y);
  });
  return 0;
}
