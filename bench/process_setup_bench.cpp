// The benchmarks run with the allocator settings of the CLI (src/process_setup.h).
#include <diffeocert/src/process_setup.h>

namespace {
const bool kTuned = [] {
  diffeocert::TuneAllocatorForBatchWork();
  return true;
}();
}  // namespace
