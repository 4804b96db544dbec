// Packed, cache-blocked GEMM with float32 results: C[M, N] = epilogue(A[M, K] * B[K, N]), the
// operands multiplied as float32; by the bf16 micro-kernels, rounded to bfloat16 when packed
// (products exact, sums in float32); or by the int8 ones, quantized (omni/kernels/quantize.h:
// A's activations with one scale, B's weights per column; sums exact in int32).
//
// The portable half of the GEMM (this file and sgemm.cpp): packing, blocking, edge tiles and
// the task split. The other half is one micro-kernel per ISA (kernels/x86/, kernels/arm/),
// which multiplies one MR x NR tile of packed panels and applies the epilogue in registers.
//
// Packed layouts (both zero-padded to whole panels, so micro-kernels always do whole tiles of
// arithmetic and only mask what they read and write of C): K is cut into blocks of KC (the
// last one shorter); panel p of A holds rows [p * MR, p * MR + MR), panel q of B columns
// [q * NR, q * NR + NR), and
//   A: a[k block][panel][k in block][r]  (MR words per k step)
//   B: b[k block][panel][k in block][c]  (NR words per k step)
// so one micro-kernel call reads one contiguous run of each, and the panels of one K block,
// which a macro tile walks through, are contiguous too (streams the hardware prefetches).
// A word is 32 bits: one float32 per k, or for bf16 kernels the bfloat16 pair (k, k + 1) of a
// k step (k even in the low half, a K of odd length padded with a zero), the operand pairs
// vdpbf16ps multiplies; for int8 kernels the four k of a step (k = 4s in the low byte, a K
// that is not a multiple of 4 padded), the activations' operand as unsigned bytes q + 128 and
// the weights' as signed bytes q, what vpdpbusd multiplies (the +128 is taken back in the
// epilogue: row_offset or col_offset, -128 x the weights' sums). Which operand is which:
// PackedOperands. Offsets, kc and the packed sizes count words and k steps.
//
// Work split: C is cut into macro tiles (multiples of MR x NR) chosen from the micro-kernel
// and the GEMM's shape (smaller for small GEMMs, so there are tasks to share), never from the
// thread count. One task computes one macro tile over all of K, block after block in
// ascending k; every element of C is one fixed chain of FMAs (k ascending from zero) whatever
// the tiling, the number of threads or which thread runs the task: results are bitwise
// reproducible.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <utility>

#include "omni/kernels/cpu_features.h"
#include "omni/kernels/precision.h"

namespace omni::kernels::gemm {

// What a micro-kernel applies to its tile after the last K block (pointers already offset to
// the tile; every null pointer skips its step):
//   v = acc * row_scale[r] + row_shift[r] + col_shift[c] + residual_scale * residual[r][c]
//   v = max(v, 0) with relu
// where for int8 kernels acc = float(sums[r][c] + row_offset[r] + col_offset[c]) * col_scale[c]
// first (the sums are int32 bits in C between K blocks).
struct SgemmTileArgs {
  const float* row_scale = nullptr;  // [MR]
  const float* row_shift = nullptr;  // [MR]
  const float* col_shift = nullptr;  // [NR]
  const float* residual = nullptr;   // [MR][ld_residual]
  const int32_t* row_offset = nullptr;  // [MR], int8 kernels
  const int32_t* col_offset = nullptr;  // [NR], int8 kernels
  const float* col_scale = nullptr;     // [NR], int8 kernels
  size_t ld_residual = 0;
  float residual_scale = 1.0f;
  bool accumulate = false;  // C holds the sums of earlier K blocks: continue them
  bool finish = false;      // the last K block: apply the epilogue above
  bool relu = false;
  // Cache lines from `prefetch` on to fetch into L2 during the K loop, one per k: part of a
  // panel that a later call reads and that would otherwise arrive from memory on demand.
  const float* prefetch = nullptr;
  size_t prefetch_lines = 0;
};

constexpr size_t kFloatsPerLine = 16;  // of a 64-byte cache line

// One MR x NR tile: C (row stride ldc) = [C +] a_panel[kc][MR] * b_panel[kc][NR], then the
// epilogue if args.finish. Only the top-left rows x cols of C (and of the epilogue's
// operands) are read or written: tails of M and N need no copies.
using SgemmMicroKernel = void (*)(size_t kc, const float* a, const float* b, float* c, size_t ldc, size_t rows,
                                  size_t cols, const SgemmTileArgs& args);

// What a packed word holds (see above). Quads: kU8S8Quads has the activations in A (a Gemm's
// rows), kS8U8Quads the weights in A (a convolution's filters).
enum class PackedOperands { kF32, kBf16Pairs, kU8S8Quads, kS8U8Quads };

constexpr bool is_quads(PackedOperands operands) {
  return operands == PackedOperands::kU8S8Quads || operands == PackedOperands::kS8U8Quads;
}

// Whether kernels packing these operands serve a node at this precision: float32 ones at
// every precision (the fallback), the others only at their own.
constexpr bool serves(PackedOperands operands, Precision precision) {
  switch (operands) {
    case PackedOperands::kBf16Pairs:
      return precision == Precision::kBf16;
    case PackedOperands::kU8S8Quads:
    case PackedOperands::kS8U8Quads:
      return precision == Precision::kInt8;
    default:
      return true;
  }
}

struct SgemmMicroKernelInfo {
  std::string_view name;  // XNNPACK style: <dtype>_gemm_<MR>x<NR>_<isa> (sgemm_ for float32)
  Isa isa = Isa::kReference;
  PackedOperands operands = PackedOperands::kF32;
  bool needs_avx512_bf16 = false;  // beyond `isa`: vdpbf16ps (CpuFeatures::avx512_bf16)
  bool needs_avx512_vnni = false;  // beyond `isa`: vpdpbusd (CpuFeatures::avx512_vnni)
  int mr = 0, nr = 0;  // register tile
  int kc = 0;          // K block: a kc x NR panel of B stays in L1
  int mc = 0, nc = 0;  // largest macro tile (one task): multiples of mr and nr
  SgemmMicroKernel run = nullptr;
  // bf16 kernels: packs two float32 rows of k, n words (the pairs (even[i], odd[i]) of
  // BFloat16::from_float's roundings, even in the low half) at out, in the ISA's vectors: the
  // packers' inner loop.
  void (*pack_pairs)(const float* even, const float* odd, size_t n, float* out) = nullptr;
  // And one float32 row along k: n words, the pairs (in[2i], in[2i + 1]), in[j] = 0 for
  // j >= floats (floats >= 2n - 1), at out.
  void (*pack_row_pairs)(const float* in, size_t floats, size_t n, float* out) = nullptr;
  // int8 kernels, the activations' packers (quantize_int8 with inv_scale, + 128): one float32
  // row along k as n words, the bytes of in[4i + j] (in[j] = 0 for j >= floats, floats > 4n - 4);
  // and four float32 rows of k (row j, or zeros where null), n words of (k0[i], ..., k3[i]).
  void (*pack_row_quads)(const float* in, size_t floats, size_t n, float inv_scale, float* out) = nullptr;
  void (*pack_quads)(const float* const rows[4], size_t n, float inv_scale, float* out) = nullptr;
  // Time per (padded) row of C relative to the ISA's fastest kernel, measured: picks between
  // the kernels of one ISA by how much of their tile M fills.
  float row_cost = 1.0f;
  int k_per_word() const { return operands == PackedOperands::kBf16Pairs ? 2 : is_quads(operands) ? 4 : 1; }
};

// Whether this CPU runs the micro-kernel (its ISA and any feature beyond it).
bool runs_here(const SgemmMicroKernelInfo& kernel);

// The float32 micro-kernel for `isa`, or nullptr where this build has none.
const SgemmMicroKernelInfo* sgemm_microkernel(Isa isa);
// Of the micro-kernels for `isa` with these operands that run here, the one with the least
// padded work for a GEMM of M rows (for bf16: vdpbf16ps where the CPU has it, else one that
// widens the pairs to float32 for the same products), or nullptr.
const SgemmMicroKernelInfo* gemm_microkernel(Isa isa, PackedOperands operands, int64_t m);
inline const SgemmMicroKernelInfo* sgemm_microkernel(Isa isa, int64_t m) {
  return gemm_microkernel(isa, PackedOperands::kF32, m);
}

// Element (r, c) of a source matrix is data[r * row_stride + c * col_stride] (transposes are
// strides). Or, for the packers of bf16 kernels only, the bits of a bfloat16 at the same index
// of `bf16` (a constant stored so, graph::TensorData::stored_as_bf16), packed as it is; for an
// int8 kernel's weights, the quantized weight at the same index of `s8`. An int8 kernel's
// activations are float data, quantized with `inv_scale` as they are packed.
struct MatrixView {
  const float* data = nullptr;
  int64_t row_stride = 0;
  int64_t col_stride = 1;
  const uint16_t* bf16 = nullptr;  // set: the elements (data is unused)
  const int8_t* s8 = nullptr;      // set: the elements (data is unused)
  float inv_scale = 1.0f;
  float at(int64_t r, int64_t c) const { return data[r * row_stride + c * col_stride]; }
  MatrixView transposed() const { return {data, col_stride, row_stride, bf16, s8, inv_scale}; }
};

inline int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

// The whole-C epilogue; per-row, per-column and residual pointers index all of C.
struct SgemmEpilogue {
  const float* row_scale = nullptr;  // [M]
  const float* row_shift = nullptr;  // [M]
  const float* col_shift = nullptr;  // [N]
  const float* residual = nullptr;   // [M][ld_residual]
  const int32_t* row_offset = nullptr;  // [M], int8 kernels
  const int32_t* col_offset = nullptr;  // [N], int8 kernels
  const float* col_scale = nullptr;     // [N], int8 kernels
  int64_t ld_residual = 0;
  float residual_scale = 1.0f;
  bool relu = false;
};

// The blocking of one GEMM for one micro-kernel; cheap to make, made at prepare().
class SgemmPlan {
 public:
  SgemmPlan() = default;
  SgemmPlan(const SgemmMicroKernelInfo* kernel, int64_t m, int64_t n, int64_t k);

  const SgemmMicroKernelInfo& kernel() const { return *kernel_; }
  int64_t m() const { return m_; }
  int64_t n() const { return n_; }
  int64_t k() const { return k_; }
  int64_t a_panels() const { return ceil_div(m_, kernel_->mr); }
  int64_t b_panels() const { return ceil_div(n_, kernel_->nr); }
  // K steps (K, or K / 2 rounded up for bf16 pairs, K / 4 for int8 quads), K blocks of kc steps (at least one, so
  // K == 0 still runs the epilogue) and their lengths in steps.
  int64_t k_steps() const { return ceil_div(k_, kernel_->k_per_word()); }
  int64_t k_blocks() const { return k_ == 0 ? 1 : ceil_div(k_steps(), kernel_->kc); }
  int64_t block_k(int64_t kb) const { return std::min<int64_t>(kernel_->kc, k_steps() - kb * kernel_->kc); }
  // Where K block kb of panel p (of A) or q (of B) starts in a packed buffer.
  int64_t a_block_offset(int64_t p, int64_t kb) const {
    return kb * kernel_->kc * a_panels() * kernel_->mr + p * block_k(kb) * kernel_->mr;
  }
  int64_t b_block_offset(int64_t q, int64_t kb) const {
    return kb * kernel_->kc * b_panels() * kernel_->nr + q * block_k(kb) * kernel_->nr;
  }
  // Words of a packed A or B (64-byte multiples, so buffers placed back to back stay aligned).
  size_t packed_a_floats() const;
  size_t packed_b_floats() const;
  // Macro tiles: the parallel tasks of compute.
  int64_t mc() const { return mc_; }
  int64_t nc() const { return nc_; }
  int64_t tiles() const { return ceil_div(m_, mc_) * ceil_div(n_, nc_); }
  int64_t m_blocks() const { return ceil_div(m_, mc_); }
  // The B panels [first, end) that macro tile t reads.
  std::pair<int64_t, int64_t> tile_b_panels(int64_t t) const {
    const int64_t n0 = t % ceil_div(n_, nc_) * nc_;
    return {n0 / kernel_->nr, ceil_div(std::min(n_, n0 + nc_), kernel_->nr)};
  }
  // Whether the GEMM is too small to be worth waking a second thread.
  bool small() const { return static_cast<double>(m_) * n_ * k_ < 64.0 * 64.0 * 64.0; }

  // Packs panel p of A (rows p*MR...) or panel q of B into the whole packed buffer.
  void pack_a_panel(MatrixView a, int64_t p, float* packed_a) const;
  void pack_b_panel(MatrixView b, int64_t q, float* packed_b) const;
  void pack_a(MatrixView a, float* packed_a) const;  // all panels, one thread
  void pack_b(MatrixView b, float* packed_b) const;

  // Computes macro tile t of C (row stride ldc) from packed A and B.
  void compute_tile(int64_t t, const float* packed_a, const float* packed_b, float* c, int64_t ldc,
                    const SgemmEpilogue& epilogue) const;

 private:
  const SgemmMicroKernelInfo* kernel_ = nullptr;
  int64_t m_ = 0, n_ = 0, k_ = 0;
  int64_t mc_ = 1, nc_ = 1;
};

// One GEMM from strided or packed operands, packing what is not packed yet and splitting the
// tiles over `threads` threads (parallel_for). `a_packed`/`b_packed` are prepacked operands (then the
// view is unused) or null; `scratch` holds what is packed here: at least
// (a_packed ? 0 : packed_a_floats()) + (b_packed ? 0 : packed_b_floats()) floats, 64-byte aligned.
void sgemm(const SgemmPlan& plan, MatrixView a, const float* a_packed, MatrixView b, const float* b_packed, float* c,
           int64_t ldc, const SgemmEpilogue& epilogue, float* scratch, int threads);

// A 64-byte aligned float buffer for prepacked weights (kept in a KernelState).
class AlignedFloats {
 public:
  AlignedFloats() = default;
  explicit AlignedFloats(size_t count);
  AlignedFloats(AlignedFloats&& other) noexcept : data_(other.data_), size_(other.size_) {
    other.data_ = nullptr;
    other.size_ = 0;
  }
  AlignedFloats& operator=(AlignedFloats&& other) noexcept;
  AlignedFloats(const AlignedFloats&) = delete;
  AlignedFloats& operator=(const AlignedFloats&) = delete;
  ~AlignedFloats();
  float* data() { return data_; }
  const float* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  float* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace omni::kernels::gemm
