// int8 GEMM micro-kernels for AVX512-VNNI: a 12 x 32 tile (24 ZMM accumulators of int32 sums),
// one vpdpbusd per k step and vector (a quad of A broadcast, 16 quads of B): four times the
// multiply-adds of an FMA per instruction, from a quarter of the bytes. qu8s8: the activations
// (unsigned quads) in A, a Gemm's rows; qs8u8: the weights (signed quads) in A, a
// convolution's filters.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

template <bool kUnsignedA>
void run_12x32(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
               const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx512, 12, 2, simd::Avx512VnniQuads<kUnsignedA>>(kc, a, b, c, ldc, rows, cols, args);
}

// kc counts k steps (quads): 512 of them x 32 columns is the 64 KiB B panel of the float32 and
// bf16 12 x 32 kernels, over four times the K.
constexpr SgemmMicroKernelInfo quads_12x32(std::string_view name, PackedOperands operands, SgemmMicroKernel run) {
  return {.name = name,
          .isa = Isa::kAvx512,
          .operands = operands,
          .needs_avx512_vnni = true,
          .mr = 12,
          .nr = 32,
          .kc = 512,
          .mc = 240,
          .nc = 256,
          .run = run,
          .pack_row_quads = simd::store_u8_row_quads,
          .pack_quads = simd::store_u8_quads};
}

}  // namespace

extern const SgemmMicroKernelInfo qu8s8_gemm_12x32_avx512vnni =
    quads_12x32("qu8s8_gemm_12x32_avx512vnni", PackedOperands::kU8S8Quads, run_12x32<true>);
extern const SgemmMicroKernelInfo qs8u8_gemm_12x32_avx512vnni =
    quads_12x32("qs8u8_gemm_12x32_avx512vnni", PackedOperands::kS8U8Quads, run_12x32<false>);

}  // namespace omni::kernels::gemm
