// The fixed-order product kernel at 2 doubles a vector: SSE2 on x86-64 (every
// such CPU has it), the compiler's generic vectors elsewhere. The fallback the
// wider kernels must agree with bit for bit.
#define DC_LANES 2
#define DC_ROW_VECTORS 2
#define DC_COLUMNS 4
#define DC_KERNEL_NAME ProductKernelBaseline
#include <diffeocert/src/fixed_order_product_kernel.inc>
