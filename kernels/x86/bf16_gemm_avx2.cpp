// bf16 GEMM micro-kernel for AVX2 + FMA3: the packed bfloat16 pairs widened to float32 and
// multiplied by two FMAs, as vdpbf16ps would. A widened operand takes two registers, so the
// tile is 4 x 16: 8 accumulators, 4 B vectors and 2 of A in the 16 YMM registers.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_4x16(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
              const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx2, 4, 2, simd::Bf16PairsWidened<simd::Avx2>>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: 256 steps x 16 columns is sgemm_6x16_avx2's 16 KiB panel.
extern const SgemmMicroKernelInfo bf16_gemm_4x16_avx2{.name = "bf16_gemm_4x16_avx2",
                                                      .isa = Isa::kAvx2,
                                                      .operands = PackedOperands::kBf16Pairs,
                                                      .mr = 4,
                                                      .nr = 16,
                                                      .kc = 256,
                                                      .mc = 96,
                                                      .nc = 192,
                                                      .run = run_4x16,
                                                      .pack_pairs = simd::store_bf16_pairs<simd::Avx2>,
                                                      .pack_row_pairs = simd::store_bf16_row_pairs<simd::Avx2>};

}  // namespace omni::kernels::gemm
