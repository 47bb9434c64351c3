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
// together (lanes down a column, or across a row for the last rows); the
// scalar edge loop does the same arithmetic.

namespace diffeocert {
namespace fixed_order_detail {
namespace {

typedef double Vec __attribute__((vector_size(DC_LANES * 8), aligned(8), may_alias));
constexpr long kLanes = DC_LANES;

inline Vec Load(const double* p) { return *reinterpret_cast<const Vec*>(p); }
inline void Store(double* p, Vec v) { *reinterpret_cast<Vec*>(p) = v; }

// mode: 0 assign, 1 add, 2 subtract (ProductUpdate's order). C's entries
// (or vectors of them) after an add or a subtract of the sums s.
template <typename T>
inline T Updated(T c, T s, int mode) {
  return mode == 1 ? c + s : c - s;
}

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
      Store(dst, mode == 0 ? acc[c][p] : Updated(Load(dst), acc[c][p], mode));
    }
}

inline void Entry(long K, const double* A, long lda, const double* B, double* C, int mode) {
  double s = 0.0;
  for (long k = 0; k < K; ++k) s += A[k * lda] * B[k];
  *C = mode == 0 ? s : Updated(*C, s, mode);
}

// N columns of C, the rows that fill whole vectors: full tiles, then
// one-vector tiles.
template <int N>
inline void Panel(long m, long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc, int mode) {
  long i = 0;
  for (; i + DC_ROW_VECTORS * kLanes <= m; i += DC_ROW_VECTORS * kLanes)
    Tile<DC_ROW_VECTORS, N>(K, A + i, lda, B, ldb, C + i, ldc, mode);
  for (; i + kLanes <= m; i += kLanes) Tile<1, N>(K, A + i, lda, B, ldb, C + i, ldc, mode);
}

// R (< kLanes) rows of C, the last ones, with the lanes across columns
// instead: kLanes columns of B at a time, packed k by k into a buffer (in
// chunks of k), each row's entries accumulating in one vector across the
// chunks. Outputs of two rows (a map's value in the plane: V z) would
// otherwise take one scalar sum per entry.
template <int R>
inline void Rows(long n, long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc, int mode) {
  constexpr long kChunk = 128;
  double packed[kChunk * kLanes];
  long j = 0;
  for (; j + kLanes <= n; j += kLanes) {
    Vec acc[R];
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) acc[r] = Vec{};
    for (long k0 = 0; k0 < K; k0 += kChunk) {
      const long kn = K - k0 < kChunk ? K - k0 : kChunk;
      for (long c = 0; c < kLanes; ++c) {
        const double* b = B + (j + c) * ldb + k0;
        for (long k = 0; k < kn; ++k) packed[k * kLanes + c] = b[k];
      }
      const double* a = A + k0 * lda;
      for (long k = 0; k < kn; ++k) {
        const Vec b = Load(packed + k * kLanes);
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r) acc[r] += (Vec{} + a[k * lda + r]) * b;
      }
    }
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r)
      for (long c = 0; c < kLanes; ++c) {
        double* dst = C + r + (j + c) * ldc;
        *dst = mode == 0 ? acc[r][c] : Updated(*dst, acc[r][c], mode);
      }
  }
  for (; j < n; ++j)
    for (int r = 0; r < R; ++r) Entry(K, A + r, lda, B + j * ldb, C + r + j * ldc, mode);
}

template <int R>
inline void RowsUpTo(long rows, long n, long K, const double* A, long lda, const double* B, long ldb, double* C,
                     long ldc, int mode) {
  if constexpr (R > 0) {
    if (rows == R) return Rows<R>(n, K, A, lda, B, ldb, C, ldc, mode);
    RowsUpTo<R - 1>(rows, n, K, A, lda, B, ldb, C, ldc, mode);
  }
}

}  // namespace

void DC_KERNEL_NAME(long m, long n, long K, const double* A, long lda, const double* B, long ldb, double* C, long ldc,
                    int mode) {
  const long m_vectors = m / kLanes * kLanes;
  long j = 0;
  for (; j + DC_COLUMNS <= n; j += DC_COLUMNS)
    Panel<DC_COLUMNS>(m_vectors, K, A, lda, B + j * ldb, ldb, C + j * ldc, ldc, mode);
  for (; j < n; ++j) Panel<1>(m_vectors, K, A, lda, B + j * ldb, ldb, C + j * ldc, ldc, mode);
  RowsUpTo<kLanes - 1>(m - m_vectors, n, K, A + m_vectors, lda, B, ldb, C + m_vectors, ldc, mode);
}

}  // namespace fixed_order_detail
}  // namespace diffeocert
