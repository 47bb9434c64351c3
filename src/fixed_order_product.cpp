#include <diffeocert/src/fixed_order_product.h>

#include <atomic>
#include <cstdint>
#include <utility>

#include <diffeocert/src/error.h>

namespace diffeocert {
namespace fixed_order_detail {
// src/fixed_order_product_kernel.inc, one translation unit per width.
using KernelFunction = void (*)(long m, long n, long K, const double* A, long lda, const double* B, long ldb, double* C,
                                long ldc, int mode);
void ProductKernelBaseline(long, long, long, const double*, long, const double*, long, double*, long, int);
#if DIFFEOCERT_X86_PRODUCT_KERNELS
void ProductKernelAvx2(long, long, long, const double*, long, const double*, long, double*, long, int);
void ProductKernelAvx512(long, long, long, const double*, long, const double*, long, double*, long, int);
#endif
}  // namespace fixed_order_detail

namespace {

using fixed_order_detail::KernelFunction;

std::atomic<int> forced_kernel{0};  // 0: the widest supported

bool CpuRuns(ProductKernel kernel) {
  switch (kernel) {
    case ProductKernel::kSse2:
      return true;
#if DIFFEOCERT_X86_PRODUCT_KERNELS
    // libgcc's checks include the operating system's support (XCR0) for the
    // wider registers' state.
    case ProductKernel::kAvx2:
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2");
    case ProductKernel::kAvx512:
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx512f");
#else
    case ProductKernel::kAvx2:
    case ProductKernel::kAvx512:
      return false;
#endif
  }
  return false;
}

KernelFunction FunctionOf(ProductKernel kernel) {
  switch (kernel) {
#if DIFFEOCERT_X86_PRODUCT_KERNELS
    case ProductKernel::kAvx2:
      return fixed_order_detail::ProductKernelAvx2;
    case ProductKernel::kAvx512:
      return fixed_order_detail::ProductKernelAvx512;
#endif
    default:
      return fixed_order_detail::ProductKernelBaseline;
  }
}

// A column-major block: `rows` x `cols` elements from `data`, columns
// `stride` doubles apart.
struct Block {
  const double* data;
  Eigen::Index rows, cols, stride;
};

template <typename M>
Block BlockOf(const M& m) {
  return {m.data(), m.rows(), m.cols(), m.outerStride()};
}

// Whether two blocks share an element. Exact for blocks with the same column
// stride (two blocks of one matrix, the case that matters: X's corners in
// the block inverse of src/cayley.h); otherwise whether their address
// ranges meet.
bool Overlaps(Block a, Block b) {
  if (a.rows == 0 || a.cols == 0 || b.rows == 0 || b.cols == 0) return false;
  const auto begin = [](const Block& x) { return reinterpret_cast<std::uintptr_t>(x.data); };
  const auto end = [&](const Block& x) {
    return begin(x) + sizeof(double) * static_cast<std::uintptr_t>(x.stride * (x.cols - 1) + x.rows);
  };
  if (!(begin(a) < end(b) && begin(b) < end(a))) return false;
  if (a.stride != b.stride || a.rows > a.stride || b.rows > b.stride) return true;
  if (begin(b) < begin(a)) std::swap(a, b);
  const std::uintptr_t bytes = begin(b) - begin(a);
  if (bytes % sizeof(double) != 0) return true;
  // b's first element sits at row r of a's column q (of a's column grid);
  // b's columns then cover rows [r, r + b.rows) of grid columns q, q + 1, ...,
  // wrapping into the next grid column when they pass the stride.
  const auto offset = static_cast<Eigen::Index>(bytes / sizeof(double));
  const Eigen::Index q = offset / a.stride, r = offset % a.stride;
  if (q < a.cols && r < a.rows) return true;       // rows [r, ...) of columns q..
  return r + b.rows > a.stride && q + 1 < a.cols;  // the wrapped rows [0, ...) of q + 1..
}

}  // namespace

ProductKernel WidestSupportedKernel() {
  static const ProductKernel widest = CpuRuns(ProductKernel::kAvx512) ? ProductKernel::kAvx512
                                      : CpuRuns(ProductKernel::kAvx2) ? ProductKernel::kAvx2
                                                                      : ProductKernel::kSse2;
  return widest;
}

bool KernelSupported(ProductKernel kernel) { return CpuRuns(kernel); }

const char* KernelName(ProductKernel kernel) {
  switch (kernel) {
    case ProductKernel::kAvx2:
      return "avx2";
    case ProductKernel::kAvx512:
      return "avx512";
    case ProductKernel::kSse2:
      break;
  }
#if DIFFEOCERT_X86_PRODUCT_KERNELS
  return "sse2";
#else
  return "2-lane";
#endif
}

ScopedProductKernel::ScopedProductKernel(ProductKernel kernel) : previous_(forced_kernel.load()) {
  DC_THROW_UNLESS(CpuRuns(kernel));
  forced_kernel.store(static_cast<int>(kernel));
}

ScopedProductKernel::~ScopedProductKernel() { forced_kernel.store(previous_); }

void FixedOrderProduct(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
                       Eigen::Ref<Eigen::MatrixXd> C, ProductUpdate update) {
  DC_THROW_UNLESS(A.cols() == B.rows() && C.rows() == A.rows() && C.cols() == B.cols());
  if (C.size() == 0) return;
  DC_THROW_UNLESS(!Overlaps(BlockOf(C), BlockOf(A)) && !Overlaps(BlockOf(C), BlockOf(B)));
  if (A.cols() == 0) {  // every sum is empty, s = +0 (and the operands may have no storage)
    if (update == ProductUpdate::kAssign)
      C.setZero();
    else if (update == ProductUpdate::kAdd)
      C.array() += 0.0;
    else
      C.array() -= 0.0;
    return;
  }
  const int forced = forced_kernel.load(std::memory_order_relaxed);
  const ProductKernel kernel = forced != 0 ? static_cast<ProductKernel>(forced) : WidestSupportedKernel();
  FunctionOf(kernel)(C.rows(), C.cols(), A.cols(), A.data(), A.outerStride(), B.data(), B.outerStride(), C.data(),
                     C.outerStride(), static_cast<int>(update));
}

}  // namespace diffeocert
