// The fixed-order product kernel for AVX2 (4 doubles a vector). Compiled with
// -mavx2 and nothing else (no header), so no inline function built for AVX2
// can leak into code that runs on every CPU; called only after the
// dispatcher checked the CPU (src/fixed_order_product.cpp).
#define DC_LANES 4
#define DC_ROW_VECTORS 2
#define DC_COLUMNS 4
#define DC_KERNEL_NAME ProductKernelAvx2
#include <diffeocert/src/fixed_order_product_kernel.inc>
