// Process-wide settings for the programs (CLI, benchmarks), not for the
// libraries: a library must not change its host's allocator.
#pragma once

namespace diffeocert {

// glibc malloc: keep freed blocks on the heap instead of returning them with
// munmap/trim. The effective weights, sweeps and batched evaluations create
// many temporaries of 0.1-10 MB; by default each is a fresh mmap whose pages
// fault in again on every use (half the time of loading a paper-size model).
void TuneAllocatorForBatchWork();

}  // namespace diffeocert
