// SGEMM micro-kernels for AVX-512: tiles of MR rows x 32 columns (two ZMM per row), with A
// broadcast straight from memory into the FMA. 8 x 32 keeps 16 accumulators; 12 x 32 keeps
// 24 and loads less per FMA.
#include <immintrin.h>

#include "gemm/sgemm_tile.h"

namespace omni::kernels::gemm {
namespace {

struct Avx512 {
  using Vec = __m512;
  static constexpr int kLanes = 16;
  static constexpr bool kLaneFma = false;
  static Vec zero() { return _mm512_setzero_ps(); }
  static Vec load(const float* p) { return _mm512_load_ps(p); }
  static Vec loadu(const float* p) { return _mm512_loadu_ps(p); }
  static void storeu(float* p, Vec v) { _mm512_storeu_ps(p, v); }
  static __mmask16 lane_mask(size_t n) { return static_cast<__mmask16>((1u << n) - 1); }
  static Vec load_partial(const float* p, size_t n) { return _mm512_maskz_loadu_ps(lane_mask(n), p); }
  static void store_partial(float* p, Vec v, size_t n) { _mm512_mask_storeu_ps(p, lane_mask(n), v); }
  static Vec broadcast(const float* p) { return _mm512_set1_ps(*p); }
  static Vec fma(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
  static Vec add(Vec a, Vec b) { return _mm512_add_ps(a, b); }
  static Vec mul(Vec a, Vec b) { return _mm512_mul_ps(a, b); }
  // The masked form: GCC 12's _mm512_max_ps starts from _mm512_undefined_ps() and warns.
  static Vec max(Vec a, Vec b) { return _mm512_mask_max_ps(a, __mmask16(0xffff), a, b); }
};

template <int MR>
void run_tile(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows, size_t cols,
              const SgemmTileArgs& args) {
  detail::sgemm_tile<Avx512, MR, 2>(kc, a, b, c, ldc, rows, cols, args);
}

}  // namespace

// kc: a 512 x 32 panel of B is 64 KiB, read from L2 (the prefetchers keep up with both
// panels' streams); every K block costs a load and a store of the C tile, and 512 against 128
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
