// SGEMM micro-kernel for AVX2 + FMA3: a 6 x 16 tile is 12 YMM accumulators, plus two B
// vectors and one broadcast of A: 15 of the 16 registers.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_6x16(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
              const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx2, 6, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 256 x 16 panel of B is 16 KiB, half of L1.
extern const SgemmMicroKernelInfo sgemm_6x16_avx2{
    .name = "sgemm_6x16_avx2", .isa = Isa::kAvx2, .mr = 6, .nr = 16, .kc = 256, .mc = 96, .nc = 192, .run = run_6x16};

}  // namespace omni::kernels::gemm
