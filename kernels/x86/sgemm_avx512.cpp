// SGEMM micro-kernels for AVX-512: tiles of MR rows x 32 columns (two ZMM per row), with A
// broadcast straight from memory into the FMA. 8 x 32 keeps 16 accumulators; 12 x 32 keeps
// 24 and loads less per FMA.
#include "gemm/sgemm_tile.h"
#include "simd/vec.h"

namespace omni::kernels::gemm {
namespace {

template <int MR>
void run_tile(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
              const SgemmTileArgs& args) {
  detail::sgemm_tile<simd::Avx512, MR, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 512 x 32 panel of B is 64 KiB, read from L2 (compute_tile fetches the next one
// ahead); every K block costs a load and a store of the C tile, and 512 against 128
// made the Sgemm benches 4-7% faster, the policy 5% (bench/, Zen 5). 8 x 32 costs ~3% more per
// row than 12 x 32 but pads M = 64, 128, 256 not at all.
extern const SgemmMicroKernelInfo sgemm_8x32_avx512{.name = "sgemm_8x32_avx512",
                                                    .isa = Isa::kAvx512,
                                                    .mr = 8,
                                                    .nr = 32,
                                                    .kc = 512,
                                                    .mc = 256,
                                                    .nc = 256,
                                                    .run = run_tile<8>,
                                                    .row_cost = 1.03f};
extern const SgemmMicroKernelInfo sgemm_12x32_avx512{.name = "sgemm_12x32_avx512",
                                                     .isa = Isa::kAvx512,
                                                     .mr = 12,
                                                     .nr = 32,
                                                     .kc = 512,
                                                     .mc = 240,
                                                     .nc = 256,
                                                     .run = run_tile<12>};

}  // namespace omni::kernels::gemm
