#include "src/process_setup.h"

#include <malloc.h>

namespace diffeocert {

void TuneAllocatorForBatchWork() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MB come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // and stay there when freed
  mallopt(M_TOP_PAD, 64 << 20);          // grow the heap in large steps (virtual memory only)
}

}  // namespace diffeocert
