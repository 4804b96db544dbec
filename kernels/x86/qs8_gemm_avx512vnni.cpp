// int8 GEMM micro-kernel for AVX512-VNNI: a 12 x 32 tile (24 ZMM accumulators of int32 sums),
// one vpdpbusd per k step and vector (an unsigned quad of A broadcast, 16 signed quads of B):
// four times the multiply-adds of an FMA per instruction, from a quarter of the bytes.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_12x32(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
               const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx512, 12, 2, simd::Avx512VnniU8S8Quads>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc counts k steps (quads): 512 of them x 32 columns is the 64 KiB B panel of the float32 and
// bf16 12 x 32 kernels, over four times the K.
extern const SgemmMicroKernelInfo qs8_gemm_12x32_avx512vnni{.name = "qs8_gemm_12x32_avx512vnni",
                                                            .isa = Isa::kAvx512,
                                                            .operands = PackedOperands::kU8S8Quads,
                                                            .needs_avx512_vnni = true,
                                                            .mr = 12,
                                                            .nr = 32,
                                                            .kc = 512,
                                                            .mc = 240,
                                                            .nc = 256,
                                                            .run = run_12x32,
                                                            .pack_row_quads = simd::store_u8_row_quads};

}  // namespace omni::kernels::gemm
