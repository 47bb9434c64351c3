#include <diffeocert/src/process_setup.h>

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

constexpr uintptr_t kSmallPage = 4096;
constexpr uintptr_t kHugePage = uintptr_t{2} << 20;
// glibc's per-thread arenas live in heaps of HEAP_MAX_SIZE (2 x the largest
// mmap threshold: 64 MB on 64-bit), each aligned to its size.
constexpr uintptr_t kThreadHeap = uintptr_t{64} << 20;

uintptr_t HugePageBoundaryAtOrAbove(uintptr_t a) { return (a + kHugePage - 1) & ~(kHugePage - 1); }

// A heap whose free top starts at `first` (a block just freed there): a block
// that is never freed nor touched past its header takes the heap up to `start`,
// so that the next blocks begin there. The pointer is volatile so that the
// compiler cannot drop the allocation as unused (GCC does, for a malloc whose
// result goes nowhere).
void* volatile heap_filler = nullptr;
thread_local void* volatile worker_filler = nullptr;
void FillHeapUpTo(uintptr_t first, uintptr_t start, void* volatile* filler) {
  constexpr size_t kChunkOverhead = 4 * sizeof(size_t);  // malloc's header, with margin
  *filler = std::malloc(start - first - 2 * kChunkOverhead);
}

void AdviseHugePages(uintptr_t lo, uintptr_t hi) {
  lo = HugePageBoundaryAtOrAbove(lo);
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
    const auto first = reinterpret_cast<uintptr_t>(probe);
    const uintptr_t heap = first & ~(kThreadHeap - 1);
    // Only a thread heap: the main arena's chunks lie in the brk heap, far below mmap space.
    const bool thread_heap = heap > reinterpret_cast<uintptr_t>(sbrk(0));
    if (thread_heap) AdviseHugePages(heap, heap + kThreadHeap);
    std::free(probe);
    // The heap's first 2 MB hold its header and earlier blocks (4 KB pages
    // already): a filler up to the next boundary, as for the main heap, so
    // that the worker's blocks start where 2 MB pages can back them (a
    // worker decoding tv_paper_size took ~520 faults there).
    if (thread_heap) FillHeapUpTo(first, HugePageBoundaryAtOrAbove(first + 2 * kSmallPage), &worker_filler);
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
  // a fault costs ~5-14 us; loading tv_paper_size touched 40 MB in 10,000 faults.
  // The main heap: a block larger than its free top makes it grow now, by the
  // block and a top pad of 256 MB (virtual memory: pages come on first touch),
  // and that is advised (from past the pages touched so far, below); growth
  // beyond it later is not (glibc has no hook for it, only the
  // glibc.malloc.hugetlb tunable read at exec).
  mallopt(M_TOP_PAD, 256 << 20);
  const size_t probe_size = mallinfo2().keepcost + kSmallPage;
  void* probe = std::malloc(probe_size);
  mallopt(M_TOP_PAD, 64 << 20);
  if (!probe) return false;
  // A 2 MB page can only back a range none of whose 4 KB pages was touched
  // before the advice, and malloc has just written the new top's header
  // behind the probe: advise from the first boundary past that page, and let
  // a never-freed filler (only its header is touched) take the heap up to it,
  // so that the next blocks start there. Advising from the probe (as before)
  // left the first ~2 MB of blocks on 4 KB pages: up to ~500 faults of ~14 us.
  const auto first = reinterpret_cast<uintptr_t>(probe);
  const uintptr_t start = HugePageBoundaryAtOrAbove(first + probe_size + kSmallPage);
  AdviseHugePages(start, reinterpret_cast<uintptr_t>(sbrk(0)));
  std::free(probe);
  FillHeapUpTo(first, start, &heap_filler);
  static AdviseWorkerHeaps* workers = new AdviseWorkerHeaps();  // for the process's life
  (void)workers;
  return true;
}

}  // namespace diffeocert
