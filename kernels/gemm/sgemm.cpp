#include "sgemm.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>

#include "omni/kernels/half.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/quantize.h"
#include "sgemm_microkernels.h"

namespace omni::kernels::gemm {

namespace {

constexpr const SgemmMicroKernelInfo* kMicroKernels[] = {
#if defined(__x86_64__)
    &sgemm_6x16_avx2,
    &sgemm_8x32_avx512,
    &sgemm_12x32_avx512,
    &bf16_gemm_12x32_avx512bf16,
    &bf16_gemm_12x32_avx512,
    &bf16_gemm_4x16_avx2,
    &qu8s8_gemm_12x32_avx512vnni,
    &qs8u8_gemm_12x32_avx512vnni,
#endif
#if defined(__aarch64__)
    &sgemm_8x8_neon,
#endif
    nullptr,  // keeps the array non-empty on other architectures
};

size_t round_to_cache_line(size_t floats) { return (floats + 15) / 16 * 16; }

}  // namespace

std::span<const SgemmMicroKernelInfo* const> all_sgemm_microkernels() {
  return {kMicroKernels, std::size(kMicroKernels) - 1};
}

const SgemmMicroKernelInfo* sgemm_microkernel(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2: return &sgemm_6x16_avx2;
    case Isa::kAvx512: return &sgemm_12x32_avx512;
#endif
#if defined(__aarch64__)
    case Isa::kNeon: return &sgemm_8x8_neon;
#endif
    default: return nullptr;
  }
}

bool runs_here(const SgemmMicroKernelInfo& kernel) {
  return isa_available(kernel.isa) && (!kernel.needs_avx512_bf16 || cpu_features().avx512_bf16) &&
         (!kernel.needs_avx512_vnni || cpu_features().avx512_vnni);
}

const SgemmMicroKernelInfo* gemm_microkernel(Isa isa, PackedOperands operands, int64_t m) {
  const SgemmMicroKernelInfo* best = nullptr;
  double best_cost = 0.0;
  for (const SgemmMicroKernelInfo* uk : all_sgemm_microkernels()) {
    if (uk->isa != isa || uk->operands != operands || !runs_here(*uk)) continue;
    const double cost = static_cast<double>(ceil_div(std::max<int64_t>(m, 1), uk->mr) * uk->mr) * uk->row_cost;
    if (!best || cost < best_cost) best = uk, best_cost = cost;
  }
  return best;
}

SgemmPlan::SgemmPlan(const SgemmMicroKernelInfo* kernel, int64_t m, int64_t n, int64_t k)
    : kernel_(kernel), m_(m), n_(n), k_(k) {
  // Start from the micro-kernel's macro tile (no larger than C), then halve it, N first
  // (a column of tiles over all of M keeps its B panels to itself), until there are enough
  // tasks for a few threads to balance (or the tiles are single panels). Each dimension is
  // cut evenly (120 + 8 rows would be a task and a crumb), and into an even count of tiles
  // where it can be: threads take contiguous runs of tiles (schedule static, which keeps a
  // thread on the rows or columns it packed), and an odd count leaves one a tile more.
  constexpr int64_t kMinTasks = 8;
  const int64_t mr = kernel->mr, nr = kernel->nr;
  auto round_up = [](int64_t x, int64_t to) { return std::max(to, ceil_div(x, to) * to); };
  auto even_cut = [&](int64_t extent, int64_t largest, int64_t unit) {
    return round_up(ceil_div(extent, ceil_div(extent, largest)), unit);
  };
  mc_ = even_cut(m, std::min<int64_t>(kernel->mc, round_up(m, mr)), mr);
  nc_ = even_cut(n, std::min<int64_t>(kernel->nc, round_up(n, nr)), nr);
  auto split = [&] {
    if (nc_ > nr) {
      nc_ = even_cut(n, round_up(nc_ / 2, nr), nr);
    } else if (mc_ > mr) {
      mc_ = even_cut(m, round_up(mc_ / 2, mr), mr);
    } else {
      return false;
    }
    return true;
  };
  while (tiles() < kMinTasks && split()) {
  }
  if (tiles() % 2 == 1 && tiles() > 1) split();
}

size_t SgemmPlan::packed_a_floats() const {
  return round_to_cache_line(static_cast<size_t>(a_panels() * kernel_->mr * k_steps()));
}
size_t SgemmPlan::packed_b_floats() const {
  return round_to_cache_line(static_cast<size_t>(b_panels() * kernel_->nr * k_steps()));
}

namespace {

// Packs k steps [first_step, first_step + steps) of `count` lines (rows of A, columns of B)
// as bf16 pair words, `width` words per step: element kk of line l is
// base[l * line_stride + kk * k_stride], rounded to nearest even; k = K (an odd K's last pair)
// and lines from `count` to `width` are zero.
// The packed word of one bf16 pair: k even in the low half, each rounded to nearest even.
// (Here, not in sgemm.h: the ISA files include that, and an inline function compiled under
// their -m flags could be the copy the linker keeps.)
uint32_t bf16_pair_word(float even, float odd) {
  return static_cast<uint32_t>(BFloat16::from_float(even).bits) |
         static_cast<uint32_t>(BFloat16::from_float(odd).bits) << 16;
}

// The most k steps of one K block (the bf16 and int8 kernels' kc).
constexpr int64_t kMaxRowSteps = 512;

void pack_bf16_pairs(const SgemmMicroKernelInfo& kernel, const float* base, int64_t line_stride, int64_t k_stride,
                     int64_t k, int64_t first_step, int64_t steps, int64_t count, int64_t width, float* out) {
  auto put = [](float* to, uint32_t word) { std::memcpy(to, &word, sizeof(word)); };
  if (k_stride == 1 && line_stride != 1 && steps <= kMaxRowSteps) {
    // A line's k are contiguous (a row-major A): each line's words in the kernel's vectors,
    // then spread over the steps.
    float words[kMaxRowSteps];
    const int64_t k0 = 2 * first_step;
    const size_t floats = static_cast<size_t>(std::min(2 * steps, k - k0));
    for (int64_t l = 0; l < count; ++l) {
      kernel.pack_row_pairs(base + l * line_stride + k0, floats, static_cast<size_t>(steps), words);
      for (int64_t step = 0; step < steps; ++step) std::memcpy(out + step * width + l, words + step, sizeof(float));
    }
    for (int64_t step = 0; step < steps; ++step) std::fill(out + step * width + count, out + (step + 1) * width, 0.0f);
    return;
  }
  for (int64_t step = 0; step < steps; ++step, out += width) {
    const int64_t k0 = 2 * (first_step + step);
    const float* even = base + k0 * k_stride;
    const float* odd = k0 + 1 < k ? even + k_stride : nullptr;
    if (odd && line_stride == 1) {  // lines contiguous (a row-major B): the kernel's vector packing
      kernel.pack_pairs(even, odd, static_cast<size_t>(count), out);
    } else {
      for (int64_t l = 0; l < count; ++l) {
        put(out + l, bf16_pair_word(even[l * line_stride], odd ? odd[l * line_stride] : 0.0f));
      }
    }
    std::fill(out + count, out + width, 0.0f);
  }
}

// pack_bf16_pairs for elements that are bfloat16 already (MatrixView::bf16): packed as they
// are. At load only (constants), so plain scalar code.
void pack_stored_bf16_pairs(const uint16_t* base, int64_t line_stride, int64_t k_stride, int64_t k, int64_t first_step,
                            int64_t steps, int64_t count, int64_t width, float* out) {
  for (int64_t step = 0; step < steps; ++step, out += width) {
    const int64_t k0 = 2 * (first_step + step);
    const uint16_t* even = base + k0 * k_stride;
    const bool has_odd = k0 + 1 < k;
    for (int64_t l = 0; l < count; ++l) {
      const uint32_t odd = has_odd ? even[l * line_stride + k_stride] : 0u;
      const uint32_t word = uint32_t{even[l * line_stride]} | odd << 16;
      std::memcpy(out + l, &word, sizeof word);
    }
    std::fill(out + count, out + width, 0.0f);
  }
}

// The int8 kernels' packing of k steps [first_step, first_step + steps) of `count` lines as
// quad words, `width` words per step (see sgemm.h): element kk of line l is
// base[l * line_stride + kk * k_stride]; k >= K and lines from `count` to `width` are 0
// (a byte 128 in A: the quantized 0).
// The activations: float32 quantized with inv_scale, unsigned bytes q + 128; a line's k
// contiguous (a row-major A): each line's words in the kernel's vectors, then spread over the
// steps; lines contiguous (a row-major B): four rows of k at a time, in the kernel's vectors.
void pack_u8_quads(const SgemmMicroKernelInfo& kernel, const float* base, int64_t line_stride, int64_t k_stride,
                   float inv_scale, int64_t k, int64_t first_step, int64_t steps, int64_t count, int64_t width,
                   float* out) {
  constexpr uint32_t kZeros = 0x80808080u;
  auto put = [](float* to, uint32_t word) { std::memcpy(to, &word, sizeof(word)); };
  if (k_stride == 1 && steps <= kMaxRowSteps) {
    float words[kMaxRowSteps];
    const int64_t k0 = 4 * first_step;
    const size_t floats = static_cast<size_t>(std::min(4 * steps, k - k0));
    for (int64_t l = 0; l < count; ++l) {
      kernel.pack_row_quads(base + l * line_stride + k0, floats, static_cast<size_t>(steps), inv_scale, words);
      for (int64_t step = 0; step < steps; ++step) std::memcpy(out + step * width + l, words + step, sizeof(float));
    }
    for (int64_t step = 0; step < steps; ++step) {
      for (int64_t l = count; l < width; ++l) put(out + step * width + l, kZeros);
    }
    return;
  }
  if (line_stride == 1) {
    for (int64_t step = 0; step < steps; ++step, out += width) {
      const int64_t k0 = 4 * (first_step + step);
      const float* rows[4];
      for (int64_t j = 0; j < 4; ++j) rows[j] = k0 + j < k ? base + (k0 + j) * k_stride : nullptr;
      kernel.pack_quads(rows, static_cast<size_t>(count), inv_scale, out);
      for (int64_t l = count; l < width; ++l) put(out + l, kZeros);
    }
    return;
  }
  for (int64_t step = 0; step < steps; ++step, out += width) {
    const int64_t k0 = 4 * (first_step + step);
    for (int64_t l = 0; l < width; ++l) {
      uint32_t word = kZeros;
      for (int64_t j = 0; l < count && j < 4 && k0 + j < k; ++j) {
        const uint32_t byte =
            static_cast<uint32_t>(quantize_int8(base[l * line_stride + (k0 + j) * k_stride], inv_scale) + 128);
        word = (word & ~(0xffu << (8 * j))) | byte << (8 * j);
      }
      put(out + l, word);
    }
  }
}

// The weights: quantized already (MatrixView::s8), signed bytes as they are. At load only
// (constants), so plain scalar code.
void pack_s8_quads(const int8_t* base, int64_t line_stride, int64_t k_stride, int64_t k, int64_t first_step,
                   int64_t steps, int64_t count, int64_t width, float* out) {
  for (int64_t step = 0; step < steps; ++step, out += width) {
    const int64_t k0 = 4 * (first_step + step);
    for (int64_t l = 0; l < width; ++l) {
      uint32_t word = 0;
      for (int64_t j = 0; l < count && j < 4 && k0 + j < k; ++j) {
        word |= static_cast<uint32_t>(static_cast<uint8_t>(base[l * line_stride + (k0 + j) * k_stride])) << (8 * j);
      }
      std::memcpy(out + l, &word, sizeof word);
    }
  }
}

// A whole panel of a row-major A (MR rows, kc columns from src, rows row_stride apart): k by
// k, the MR values of one k written together, so the stores stream instead of striding.
template <int MR>
void pack_a_rows(const float* src, int64_t row_stride, int64_t kc, float* out) {
  for (int64_t kk = 0; kk < kc; ++kk, out += MR) {
    for (int r = 0; r < MR; ++r) out[r] = src[r * row_stride + kk];
  }
}

}  // namespace

void SgemmPlan::pack_a_panel(MatrixView a, int64_t p, float* packed_a) const {
  const int64_t mr = kernel_->mr;
  const int64_t row0 = p * mr;
  const int64_t rows = std::min(mr, m_ - row0);
  for (int64_t kb = 0; kb < k_blocks(); ++kb) {
    const int64_t k0 = kb * kernel_->kc, kc = block_k(kb);
    float* out = packed_a + a_block_offset(p, kb);
    if (kernel_->operands == PackedOperands::kU8S8Quads) {
      pack_u8_quads(*kernel_, a.data + row0 * a.row_stride, a.row_stride, a.col_stride, a.inv_scale, k_, k0, kc, rows,
                    mr, out);
      continue;
    }
    if (kernel_->operands == PackedOperands::kS8U8Quads) {
      pack_s8_quads(a.s8 + row0 * a.row_stride, a.row_stride, a.col_stride, k_, k0, kc, rows, mr, out);
      continue;
    }
    if (kernel_->operands == PackedOperands::kBf16Pairs) {
      if (a.bf16) {
        pack_stored_bf16_pairs(a.bf16 + row0 * a.row_stride, a.row_stride, a.col_stride, k_, k0, kc, rows, mr, out);
      } else {
        pack_bf16_pairs(*kernel_, a.data + row0 * a.row_stride, a.row_stride, a.col_stride, k_, k0, kc, rows, mr, out);
      }
      continue;
    }
    if (rows == mr && a.col_stride == 1) {
      const float* src = a.data + row0 * a.row_stride + k0;
      switch (mr) {
        case 6: pack_a_rows<6>(src, a.row_stride, kc, out); continue;
        case 8: pack_a_rows<8>(src, a.row_stride, kc, out); continue;
        case 12: pack_a_rows<12>(src, a.row_stride, kc, out); continue;
        default: break;
      }
    }
    if (rows < mr) std::fill(out, out + mr * kc, 0.0f);
    for (int64_t r = 0; r < rows; ++r) {
      const float* src = a.data + (row0 + r) * a.row_stride + k0 * a.col_stride;
      for (int64_t kk = 0; kk < kc; ++kk) out[kk * mr + r] = src[kk * a.col_stride];
    }
  }
}

namespace {

// Rows of a B panel from a row-major B: NR is a compile-time constant so each row is a few
// vector moves instead of a memmove call.
template <int NR>
void pack_b_rows(const float* src, int64_t row_stride, int64_t k, float* dst) {
  for (int64_t kk = 0; kk < k; ++kk, src += row_stride, dst += NR) {
    for (int i = 0; i < NR; ++i) dst[i] = src[i];
  }
}

}  // namespace

void SgemmPlan::pack_b_panel(MatrixView b, int64_t q, float* packed_b) const {
  const int64_t nr = kernel_->nr;
  const int64_t col0 = q * nr;
  const int64_t cols = std::min(nr, n_ - col0);
  for (int64_t kb = 0; kb < k_blocks(); ++kb) {
    const int64_t k0 = kb * kernel_->kc, kc = block_k(kb);
    float* out = packed_b + b_block_offset(q, kb);
    if (kernel_->operands == PackedOperands::kU8S8Quads) {
      pack_s8_quads(b.s8 + col0 * b.col_stride, b.col_stride, b.row_stride, k_, k0, kc, cols, nr, out);
      continue;
    }
    if (kernel_->operands == PackedOperands::kS8U8Quads) {
      pack_u8_quads(*kernel_, b.data + col0 * b.col_stride, b.col_stride, b.row_stride, b.inv_scale, k_, k0, kc, cols,
                    nr, out);
      continue;
    }
    if (kernel_->operands == PackedOperands::kBf16Pairs) {
      if (b.bf16) {
        pack_stored_bf16_pairs(b.bf16 + col0 * b.col_stride, b.col_stride, b.row_stride, k_, k0, kc, cols, nr, out);
      } else {
        pack_bf16_pairs(*kernel_, b.data + col0 * b.col_stride, b.col_stride, b.row_stride, k_, k0, kc, cols, nr, out);
      }
      continue;
    }
    if (b.col_stride == 1) {  // rows of B are contiguous: copy the panel's part of each
      const float* src = b.data + k0 * b.row_stride + col0;
      if (cols == nr && nr == 8) {
        pack_b_rows<8>(src, b.row_stride, kc, out);
      } else if (cols == nr && nr == 16) {
        pack_b_rows<16>(src, b.row_stride, kc, out);
      } else if (cols == nr && nr == 32) {
        pack_b_rows<32>(src, b.row_stride, kc, out);
      } else {
        for (int64_t kk = 0; kk < kc; ++kk) {
          std::copy(src + kk * b.row_stride, src + kk * b.row_stride + cols, out + kk * nr);
          std::fill(out + kk * nr + cols, out + (kk + 1) * nr, 0.0f);
        }
      }
      continue;
    }
    // B transposed (columns contiguous): read each column along k.
    if (cols < nr) std::fill(out, out + nr * kc, 0.0f);
    for (int64_t col = 0; col < cols; ++col) {
      const float* src = b.data + (col0 + col) * b.col_stride + k0 * b.row_stride;
      for (int64_t kk = 0; kk < kc; ++kk) out[kk * nr + col] = src[kk * b.row_stride];
    }
  }
}

void SgemmPlan::pack_a(MatrixView a, float* packed_a) const {
  for (int64_t p = 0; p < a_panels(); ++p) pack_a_panel(a, p, packed_a);
}
void SgemmPlan::pack_b(MatrixView b, float* packed_b) const {
  for (int64_t q = 0; q < b_panels(); ++q) pack_b_panel(b, q, packed_b);
}

void SgemmPlan::compute_tile(int64_t t, const float* packed_a, const float* packed_b, float* c, int64_t ldc,
                             const SgemmEpilogue& ep) const {
  const SgemmMicroKernelInfo& uk = *kernel_;
  const int64_t mr = uk.mr, nr = uk.nr;
  const int64_t tiles_n = ceil_div(n_, nc_);
  const int64_t m0 = t / tiles_n * mc_, m1 = std::min<int64_t>(m_, m0 + mc_);
  const int64_t n0 = t % tiles_n * nc_, n1 = std::min<int64_t>(n_, n0 + nc_);
  for (int64_t kb = 0; kb < k_blocks(); ++kb) {
    const size_t kc = static_cast<size_t>(block_k(kb));
    SgemmTileArgs args;
    args.accumulate = kb > 0;
    args.finish = kb + 1 == k_blocks();
    args.relu = ep.relu;
    args.residual_scale = ep.residual_scale;
    args.ld_residual = static_cast<size_t>(ep.ld_residual);
    for (int64_t j = n0; j < n1; j += nr) {
      const float* b_block = packed_b + b_block_offset(j / nr, kb);
      const int64_t cols = std::min(nr, n_ - j);
      // B panels (the weights, mostly) are read from memory once per run, and on the first
      // call of a panel its lines would arrive on demand: the calls of one panel each fetch an
      // equal share of the next panel the tile reads (the next column, or the first of the
      // next K block).
      const int64_t next_q = j + nr < n1 ? j / nr + 1 : n0 / nr, next_kb = j + nr < n1 ? kb : kb + 1;
      const float* next_b = packed_b + (next_kb < k_blocks() ? b_block_offset(next_q, next_kb) : 0);
      const int64_t next_lines = next_kb < k_blocks() ? ceil_div(block_k(next_kb) * nr, kFloatsPerLine) : 0;
      const int64_t share = ceil_div(next_lines, ceil_div(m1 - m0, mr));
      for (int64_t i = m0; i < m1; i += mr) {
        const int64_t first_line = std::min(next_lines, (i - m0) / mr * share);
        args.prefetch = next_b + first_line * static_cast<int64_t>(kFloatsPerLine);
        args.prefetch_lines = static_cast<size_t>(std::min(share, next_lines - first_line));
        const float* a_block = packed_a + a_block_offset(i / mr, kb);
        const int64_t rows = std::min(mr, m_ - i);
        float* c_tile = c + i * ldc + j;
        if (args.finish) {
          args.row_scale = ep.row_scale ? ep.row_scale + i : nullptr;
          args.row_shift = ep.row_shift ? ep.row_shift + i : nullptr;
          args.col_shift = ep.col_shift ? ep.col_shift + j : nullptr;
          args.row_offset = ep.row_offset ? ep.row_offset + i : nullptr;
          args.col_offset = ep.col_offset ? ep.col_offset + j : nullptr;
          args.col_scale = ep.col_scale ? ep.col_scale + j : nullptr;
          args.residual = ep.residual ? ep.residual + i * ep.ld_residual + j : nullptr;
        }
        uk.run(kc, a_block, b_block, c_tile, static_cast<size_t>(ldc), static_cast<size_t>(rows),
               static_cast<size_t>(cols), args);
      }
    }
  }
}

void sgemm(const SgemmPlan& plan, MatrixView a, const float* a_packed, MatrixView b, const float* b_packed, float* c,
           int64_t ldc, const SgemmEpilogue& epilogue, float* scratch, int threads) {
  float* a_buffer = a_packed ? nullptr : scratch;
  float* b_buffer = b_packed ? nullptr : scratch + (a_packed ? 0 : plan.packed_a_floats());
  const float* pa = a_packed ? a_packed : a_buffer;
  const float* pb = b_packed ? b_packed : b_buffer;
  const int team = plan.small() ? 1 : threads;
  if (a_buffer) parallel_for(team, plan.a_panels(), [&](int64_t p) { plan.pack_a_panel(a, p, a_buffer); });
  if (b_buffer) parallel_for(team, plan.b_panels(), [&](int64_t q) { plan.pack_b_panel(b, q, b_buffer); });
  parallel_for(team, plan.tiles(), [&](int64_t t) { plan.compute_tile(t, pa, pb, c, ldc, epilogue); });
}

AlignedFloats::AlignedFloats(size_t count) : size_(count) {
  const size_t bytes = std::max<size_t>(64, (count * sizeof(float) + 63) / 64 * 64);
  data_ = static_cast<float*>(std::aligned_alloc(64, bytes));
  if (!data_) throw std::bad_alloc();
  std::memset(data_, 0, bytes);
}

AlignedFloats& AlignedFloats::operator=(AlignedFloats&& other) noexcept {
  if (this != &other) {
    std::free(data_);
    data_ = other.data_;
    size_ = other.size_;
    other.data_ = nullptr;
    other.size_ = 0;
  }
  return *this;
}

AlignedFloats::~AlignedFloats() { std::free(data_); }

}  // namespace omni::kernels::gemm
