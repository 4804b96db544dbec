// SGEMM micro-kernel for aarch64 NEON: an 8 x 8 tile is 16 Q accumulators; each k loads two
// vectors of A and two of B and multiplies by A's lanes (fmla by element): 20 of 32 registers.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

void run_8x8(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
             const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Neon, 8, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 256 x 8 panel of B is 8 KiB, a quarter of a 32 KiB L1 (Cortex-A78: 64 KiB).
extern const SgemmMicroKernelInfo sgemm_8x8_neon{
    .name = "sgemm_8x8_neon", .isa = Isa::kNeon, .mr = 8, .nr = 8, .kc = 256, .mc = 128, .nc = 128, .run = run_8x8};

}  // namespace omni::kernels::gemm
