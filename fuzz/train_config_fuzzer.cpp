// The training configuration JSON (train --config).
#include "fuzz/fuzz_support.h"
#include <diffeocert/train/trainer.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    const train::TrainConfig c = train::TrainConfigFromJson(fuzz::AsString(data, size), "fuzz.json");
    c.Validate();
    (void)train::TrainConfigToJson(c);
  });
  return 0;
}
