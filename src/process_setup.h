// Process-wide settings for the programs (CLI, benchmarks), not for the
// libraries: a library must not change its host's allocator.
#pragma once

namespace diffeocert {

// glibc malloc: keep freed blocks on the heap instead of returning them with
// munmap/trim (the effective weights, sweeps and batched evaluations create
// many temporaries of 0.1-10 MB; by default each is a fresh mmap whose pages
// fault in again on every use), and back the heaps, the main one and each
// TBB worker's, with 2 MB pages where the kernel allows (THP "madvise"):
// loading tv_paper_size in a fresh process took 10,000 page faults, now ~1,500.
// Returns whether the huge-page advice was given (not under AddressSanitizer,
// whose allocator replaces the heaps, nor with DIFFEOCERT_NO_THP set).
bool TuneAllocatorForBatchWork();

}  // namespace diffeocert
