// bf16 GEMM micro-kernel for AVX512-BF16: a 12 x 32 tile (24 ZMM accumulators), one
// vdpbf16ps per k step (a bfloat16 pair of A broadcast, 16 pairs of B) and vector: twice the
// multiply-adds of an FMA per instruction, from half the bytes.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_12x32(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
               const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx512, 12, 2, simd::Avx512Bf16Pairs>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc counts k steps (pairs): 512 of them x 32 columns is the 64 KiB B panel of
// sgemm_12x32_avx512, and half as many K blocks.
extern const SgemmMicroKernelInfo bf16_gemm_12x32_avx512bf16{.name = "bf16_gemm_12x32_avx512bf16",
                                                             .isa = Isa::kAvx512,
                                                             .operands = PackedOperands::kBf16Pairs,
                                                             .needs_avx512_bf16 = true,
                                                             .mr = 12,
                                                             .nr = 32,
                                                             .kc = 512,
                                                             .mc = 240,
                                                             .nc = 256,
                                                             .run = run_12x32,
                                                             .pack_pairs = simd::store_bf16_pairs<simd::Avx512>,
                                                             .pack_row_pairs = simd::store_bf16_row_pairs<simd::Avx512>};

}  // namespace omni::kernels::gemm
