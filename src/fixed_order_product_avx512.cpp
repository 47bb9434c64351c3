// The fixed-order product kernel for AVX-512 (8 doubles a vector; 24 of the
// 32 registers accumulate). Compiled with -mavx512f and nothing else (no
// header), so no inline function built for AVX-512 can leak into code that
// runs on every CPU; called only after the dispatcher checked the CPU
// (src/fixed_order_product.cpp).
#define DC_LANES 8
#define DC_ROW_VECTORS 3
#define DC_COLUMNS 8
#define DC_KERNEL_NAME ProductKernelAvx512
#include <diffeocert/src/fixed_order_product_kernel.inc>
