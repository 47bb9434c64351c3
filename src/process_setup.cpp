#include "src/process_setup.h"

#include <malloc.h>
#include <sys/mman.h>
#include <tbb/task_scheduler_observer.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>

namespace diffeocert {

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;  // gcc
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;  // clang
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

constexpr uintptr_t kHugePage = uintptr_t{2} << 20;
// glibc's per-thread arenas live in heaps of HEAP_MAX_SIZE (2 x the largest
// mmap threshold: 64 MB on 64-bit), each aligned to its size.
constexpr uintptr_t kThreadHeap = uintptr_t{64} << 20;

void AdviseHugePages(uintptr_t lo, uintptr_t hi) {
  lo = (lo + kHugePage - 1) & ~(kHugePage - 1);
  hi &= ~(kHugePage - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);  // advice: failure is harmless
}

// Every TBB worker's first allocation makes its arena, which glibc keeps for
// that thread; the observer advises that arena's heap as the main heap is
// advised below, once per worker (workers enter the arena again after every
// idle spell: no syscall each time).
class AdviseWorkerHeaps final : public tbb::task_scheduler_observer {
 public:
  AdviseWorkerHeaps() { observe(true); }
  void on_scheduler_entry(bool is_worker) override {
    thread_local bool advised = false;
    if (!is_worker || advised) return;
    advised = true;
    void* probe = std::malloc(4096);
    if (!probe) return;
    const uintptr_t heap = reinterpret_cast<uintptr_t>(probe) & ~(kThreadHeap - 1);
    // Only a thread heap: the main arena's chunks lie in the brk heap, far below mmap space.
    if (heap > reinterpret_cast<uintptr_t>(sbrk(0))) AdviseHugePages(heap, heap + kThreadHeap);
    std::free(probe);
  }
};

}  // namespace

bool TuneAllocatorForBatchWork() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MB come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // and stay there when freed
  mallopt(M_TOP_PAD, 64 << 20);          // grow the heap in large steps (virtual memory only)
  // AddressSanitizer's allocator replaces malloc's heaps: nothing to advise.
  // DIFFEOCERT_NO_THP: to measure what the advice gives.
  if (kAddressSanitizer || std::getenv("DIFFEOCERT_NO_THP")) return false;
  // Back the heaps with 2 MB pages where the kernel allows it (THP "madvise"
  // mode): one page fault per 2 MB instead of per 4 KB. On this project's VMs
  // a fault costs ~5 us; loading tv_paper_size touched 40 MB in 10,000 faults.
  // The main heap: a block larger than its free top makes it grow now, by the
  // block and a top pad of 256 MB (virtual memory: pages come on first touch),
  // and all of that is advised; growth beyond it later is not (glibc has no
  // hook for it, only the glibc.malloc.hugetlb tunable read at exec).
  mallopt(M_TOP_PAD, 256 << 20);
  void* probe = std::malloc(mallinfo2().keepcost + (1 << 20));
  mallopt(M_TOP_PAD, 64 << 20);
  if (!probe) return false;
  AdviseHugePages(reinterpret_cast<uintptr_t>(probe), reinterpret_cast<uintptr_t>(sbrk(0)));
  std::free(probe);
  static AdviseWorkerHeaps* workers = new AdviseWorkerHeaps();  // for the process's life
  (void)workers;
  return true;
}

}  // namespace diffeocert
