// Matrix products whose bits do not depend on the CPU, at its widest vectors.
//
// Every entry of C = A B is summed in one order, whatever the CPU: s = 0, then
// s = s + a(i,k) b(k,j) for k = 0, 1, ..., K-1, each product and each sum
// rounded once (no fused multiply-add, no blocking of k), and only then
// combined with C. The vector lanes hold different entries of C, so the lane
// count changes how many entries advance at once, never an entry's
// arithmetic: the SSE2, AVX2 and AVX-512 kernels give identical bits
// (FixedOrderProductTest checks each against a scalar loop). Eigen's GEMM, by
// contrast, picks its row kernels and its k blocks from the vector width, so
// an AVX build gives other bits than the portable one; that is why the
// portable build had to stay at SSE2's rate (~20 Gflop/s here) while this
// runs AVX-512 at ~70 (a 128 x 128 x 128 product, BM_FixedOrderProduct128).
//
// Used for the model's products: its effective weights (src/cayley.h,
// ComposeMonLayer), its evaluation (BiLipNet::ApplyMon), AccurateProduct, and
// in verify/ the exact sweep, the region enumeration and the weight bounds.
// Every error bound in verify/ holds for any summation order, so no proof
// depends on the order; the order makes the bits the same everywhere.
#pragma once

#include <Eigen/Core>

namespace diffeocert {

enum class ProductUpdate {
  kAssign,    // C = A B
  kAdd,       // C = C + (A B)
  kSubtract,  // C = C - (A B)
};

// C (m x n) = [C +-] A (m x K) B (K x n). Blocks and maps of column-major
// storage are taken as they are; other expressions (a transpose) are copied
// into a column-major temporary first. C must not overlap A or B.
void FixedOrderProduct(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                       Eigen::Ref<Eigen::MatrixXd> C, ProductUpdate update = ProductUpdate::kAssign);

// The kernels, by the doubles in a vector.
enum class ProductKernel { kSse2 = 2, kAvx2 = 4, kAvx512 = 8 };

// The widest kernel this CPU (and its operating system) runs.
ProductKernel WidestSupportedKernel();
bool KernelSupported(ProductKernel kernel);
const char* KernelName(ProductKernel kernel);

// For tests and benchmarks: every FixedOrderProduct in the process uses
// `kernel` while this lives (throws if this CPU cannot run it). Not for use
// while products run on other threads.
class ScopedProductKernel {
 public:
  explicit ScopedProductKernel(ProductKernel kernel);
  ~ScopedProductKernel();
  ScopedProductKernel(const ScopedProductKernel&) = delete;
  ScopedProductKernel& operator=(const ScopedProductKernel&) = delete;

 private:
  int previous_;
};

}  // namespace diffeocert
