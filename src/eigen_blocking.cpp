#include <diffeocert/src/eigen_blocking.h>

#include <Eigen/Core>

namespace diffeocert {

void PinEigenBlocking() {
  // Typical of current x86-64 cores (Eigen plans with all three: the inner
  // blocks from L1, the row and column panels from L1, L2 and L3, and a
  // panel's edge rows take other kernels that sum in another order).
  constexpr std::ptrdiff_t kKiB = 1024, kL1 = 32 * kKiB, kL2 = 1024 * kKiB, kL3 = 32 * kL2;
  // Written only when it differs: after the first call, concurrent callers only read.
  if (Eigen::l1CacheSize() != kL1 || Eigen::l2CacheSize() != kL2 || Eigen::l3CacheSize() != kL3)
    Eigen::setCpuCacheSizes(kL1, kL2, kL3);
}

}  // namespace diffeocert
