// Labelled data sets in the reference's MATLAB v5 layout, read by libmatio
// from a file (it has no in-memory reader).
#include <unistd.h>

#include <fstream>

#include "fuzz/fuzz_support.h"
#include <diffeocert/src/labelled_data.h>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace diffeocert;
  static const std::string path = "/tmp/diffeocert_fuzz_" + std::to_string(::getpid()) + ".mat";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  fuzz::ExpectAcceptedOrDataError([&] {
    const LabelledData d = ReadLabelledMat(path);
    d.CheckConsistent();
  });
  ::unlink(path.c_str());
  return 0;
}
