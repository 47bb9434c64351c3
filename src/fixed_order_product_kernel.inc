// The fixed-order product kernel (src/fixed_order_product.h), written once
// and compiled once per instruction set: each translation unit that includes
// it defines DC_LANES (doubles per vector), DC_ROW_VECTORS and DC_COLUMNS (the
// register tile: DC_ROW_VECTORS * DC_LANES rows by DC_COLUMNS columns) and
// DC_KERNEL_NAME, and includes no other header, so that no inline function
// compiled for a wider instruction set can be picked by the linker for code
// that runs everywhere. Everything here but the kernel has internal linkage.
//
// An entry of C is always: s = 0; s = s + a(i,k) * b(k,j) for k = 0..K-1;
// then C = s, C + s or C - s. The tiles only choose which entries advance
// together; the scalar edge loop does the same arithmetic.

namespace diffeocert {
namespace fixed_order_detail {
namespace {

typedef double Vec __attribute__((vector_size(DC_LANES * 8), aligned(8), may_alias));
constexpr long kLanes = DC_LANES;

inline Vec Load(const double* p) { return *reinterpret_cast<const Vec*>(p); }
inline void Store(double* p, Vec v) { *reinterpret_cast<Vec*>(p) = v; }

// mode: 0 assign, 1 add, 2 subtract (ProductUpdate's order).
template <int P, int N>
inline void Tile(long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc, int mode) {
  Vec acc[N][P];
#pragma GCC unroll 16
  for (int c = 0; c < N; ++c)
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) acc[c][p] = Vec{};
  for (long k = 0; k < K; ++k) {
    Vec a[P];
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) a[p] = Load(A + k * lda + p * kLanes);
#pragma GCC unroll 16
    for (int c = 0; c < N; ++c) {
      const Vec b = Vec{} + B[k + c * ldb];
#pragma GCC unroll 4
      for (int p = 0; p < P; ++p) acc[c][p] += a[p] * b;
    }
  }
#pragma GCC unroll 16
  for (int c = 0; c < N; ++c)
#pragma GCC unroll 4
    for (int p = 0; p < P; ++p) {
      double* dst = C + c * ldc + p * kLanes;
      if (mode == 0)
        Store(dst, acc[c][p]);
      else if (mode == 1)
        Store(dst, Load(dst) + acc[c][p]);
      else
        Store(dst, Load(dst) - acc[c][p]);
    }
}

inline void Entry(long K, const double* A, long lda, const double* B, double* C, int mode) {
  double s = 0.0;
  for (long k = 0; k < K; ++k) s += A[k * lda] * B[k];
  if (mode == 0)
    *C = s;
  else if (mode == 1)
    *C = *C + s;
  else
    *C = *C - s;
}

// N columns of C: full tiles down the rows, then one-vector tiles, then
// single entries.
template <int N>
inline void Panel(long m, long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc, int mode) {
  long i = 0;
  for (; i + DC_ROW_VECTORS * kLanes <= m; i += DC_ROW_VECTORS * kLanes)
    Tile<DC_ROW_VECTORS, N>(K, A + i, lda, B, ldb, C + i, ldc, mode);
  for (; i + kLanes <= m; i += kLanes) Tile<1, N>(K, A + i, lda, B, ldb, C + i, ldc, mode);
  for (; i < m; ++i)
    for (int c = 0; c < N; ++c) Entry(K, A + i, lda, B + c * ldb, C + i + c * ldc, mode);
}

}  // namespace

void DC_KERNEL_NAME(long m, long n, long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc,
                    int mode) {
  long j = 0;
  for (; j + DC_COLUMNS <= n; j += DC_COLUMNS)
    Panel<DC_COLUMNS>(m, K, A, lda, B + j * ldb, ldb, C + j * ldc, ldc, mode);
  for (; j < n; ++j) Panel<1>(m, K, A, lda, B + j * ldb, ldb, C + j * ldc, ldc, mode);
}

}  // namespace fixed_order_detail
}  // namespace diffeocert
