// bf16 GEMM micro-kernel for AVX-512 F without AVX512-BF16: the packed bfloat16 pairs widened
// to float32 (a shift and a mask per vector) and multiplied by two FMAs, as vdpbf16ps would.
// 12 x 32: 24 accumulators, 4 widened B vectors and 2 of A.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_12x32(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
               const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx512, 12, 2, simd::Bf16PairsWidened<simd::Avx512>>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// Costlier per row than the native kernel: bf16_gemm_microkernel() takes that one where it runs.
extern const SgemmMicroKernelInfo bf16_gemm_12x32_avx512{.name = "bf16_gemm_12x32_avx512",
                                                         .isa = Isa::kAvx512,
                                                         .operands = PackedOperands::kBf16Pairs,
                                                         .mr = 12,
                                                         .nr = 32,
                                                         .kc = 512,
                                                         .mc = 240,
                                                         .nc = 256,
                                                         .run = run_12x32,
                                                         .pack_pairs = simd::store_bf16_pairs<simd::Avx512>,
                                                         .pack_row_pairs = simd::store_bf16_row_pairs<simd::Avx512>,
                                                         .row_cost = 2.0f};

}  // namespace omni::kernels::gemm
