// The partial certificates that `diffeocert merge` reads (certify --shard K/N):
// parse and validate one part, boundary share and local-constant tiles.
#include <nlohmann/json.hpp>

#include "fuzz/fuzz_support.h"
#include <diffeocert/reports/partial_certificate.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  fuzz::ExpectAcceptedOrDataError([&] {
    nlohmann::json part;
    try {
      part = nlohmann::json::parse(fuzz::AsString(data, size));
    } catch (const nlohmann::json::exception&) {
      return;  // the merge command turns this into a data error
    }
    (void)reports::PartFromJson(part, "part.json");
  });
  return 0;
}
