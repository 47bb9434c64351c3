// The last bits of a matrix product must not depend on the CPU it runs on.
#pragma once

namespace diffeocert {

// Eigen blocks a product by the cache sizes it queries with CPUID, and the
// blocks change the summation order, hence the last bits of results: the
// inner dimension is cut at 320 from ~20 KB of L1 up but at 248 at 16 KB
// (older CPUs, and Eigen's default where a virtual machine reports none), and
// the row panels, sized from L1, L2 and L3, decide which rows the edge
// kernels take (this VM reports a 48 KB L1 and a 508 MB L3; planning with
// 32 KB moved tv_paper_size's certified radius in the 12th digit). This pins
// the sizes Eigen plans with to constants (32 KB, 1 MB, 32 MB), so results
// are the same bits on every x86-64 CPU. Called where models are made, where
// training starts and by the CLI at start; a no-op once pinned. (A host that
// sets Eigen's cache sizes itself afterwards undoes it.)
void PinEigenBlocking();

}  // namespace diffeocert
