// Conv and FusedConv (Y = act(Conv(X, W, B) + R)) as packed SGEMM, per image:
//   Y[M = filters, N = out_h * out_w] = W[M, K = channels * kernel_h * kernel_w] * cols[K, N]
// W is packed into A panels once at load. cols is the image itself for a 1x1 stride-1 unpadded
// conv ("1x1"), else the im2col matrix, written straight into packed B panels in the arena
// scratch ("im2col"); when one macro tile spans all of M, each tile packs its own panels just
// before it uses them. Bias, residual and ReLU are the GEMM's epilogue, applied to each tile
// at its last K block, so the output is written once.
//
// Pixel rows. The NR-wide panels hold pixels, so a map of few pixels pads them (ResNet18's
// 7x7 layers: 49 pixels in two 32-wide panels, 77% full). Where that costs more than the
// other way round, the GEMM is the transpose,
//   Y^T[pixels, filters] = cols^T[pixels, K] * W^T[K, filters]
// with W^T packed into B panels at load, cols^T packed into A panels (MR pixels wide: 49 in
// 8-row panels is 88% full) and the bias as the epilogue's per-column shift, into C^T in the
// scratch; one pass then adds the residual, applies ReLU and writes Y. Every element is the
// same chain of FMAs either way (k ascending from zero), so the two agree bitwise.
//
// At Precision::kBf16 the bf16 micro-kernels multiply: the weights are rounded when packed at
// load, the im2col rows as each panel is packed (two rows of k staged in float32, stored as one
// row of pair words); sums and epilogue stay float32. At Precision::kInt8 (kernels::int8_conv)
// the int8 ones: the weights quantized per filter at load, the im2col rows with the node's
// input_scale as each panel is packed (four rows staged, one row of quad words), the int32
// sums made float32 with the filter's -128 x weight sum added (row_offset) and its scale as the
// epilogue's row scale, always in filter rows (no pixel rows). The forms are one template over
// the packed operands.
//
// Supports float32 1-D and 2-D convs with group == 1 and constant weights, on an ISA with an
// SGEMM micro-kernel; everything else falls back to the reference kernels.
#include <algorithm>
#include <string>

#include "constant_matrix.h"
#include "omni/graph/spatial.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/quantize.h"
#include "omni/kernels/registry.h"
#include "sgemm.h"

namespace omni::kernels {
namespace {

using gemm::PackedOperands;
using gemm::SgemmPlan;
using graph::WindowAxis;

struct ConvGemmState : KernelState {
  SgemmPlan plan;
  gemm::AlignedFloats packed_w;
  int64_t batch = 0, channels = 0, filters = 0;
  WindowAxis ah, aw;  // height (unit for 1-D convs) and width
  // im2col reads a zero-padded copy of the image (source_h x source_w per channel, in the
  // scratch after the packed panels) when the conv pads, else the image itself.
  bool padded_copy = false;
  int64_t source_h = 0, source_w = 0;
  size_t packed_floats = 0;
  bool pointwise = false;
  bool pixel_rows = false;   // the plan is the transposed GEMM (see the top of the file)
  size_t transposed_floats = 0;  // C^T [pixels, filters] in the scratch, for pixel rows
  bool has_bias = false, has_residual = false, relu = false;
  // int8: 1 / input_scale, and per filter -128 x its quantized weights' sum and
  // int8_output_scales.
  float inv_scale = 1.0f;
  std::vector<int32_t> row_offset;
  std::vector<float> row_scale;
};

std::vector<WindowAxis> conv_axes(const PrepareContext& ctx) {
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  return graph::pad_window_rank(graph::window_geometry(ctx.node(), graph::Shape(x.begin() + 2, x.end()),
                                                      std::vector<int64_t>(w.begin() + 2, w.end())),
                                2);
}

using PackPanelFn = void (*)(const ConvGemmState&, const float*, int64_t, float*);
PackPanelFn im2col_packer(int width, int64_t stride, PackedOperands operands);

// bf16 packs each column of the im2col matrix as pairs, a cost per column that the GEMM
// repays over the filters: with fewer than this many filters, bf16 is the slower (measured, 1
// thread: the demo policy's convs with 4 to 32 filters 11-72% slower than float32; the 3x240x320
// policy's with 64 and 128 filters 9-42% faster). int8 packs quads, at the same bound.
constexpr int64_t kMinBf16Filters = 64;

bool supports_conv_gemm(const PrepareContext& ctx, Isa isa, PackedOperands operands) {
  const gemm::SgemmMicroKernelInfo* uk = gemm::gemm_microkernel(isa, operands, 1);
  if (ctx.isa() != isa || !uk || !gemm::serves(operands, ctx.precision()) || !im2col_packer(uk->nr, 1, operands)) {
    return false;
  }
  const graph::Shape& x = ctx.input(0).shape;
  if (x.size() != 3 && x.size() != 4) return false;
  if (ctx.input(0).dtype != DType::kFloat32 || !ctx.input(1).is_constant()) return false;
  if (operands != PackedOperands::kF32 && ctx.input(1).shape.at(0) < kMinBf16Filters) return false;
  if (gemm::is_quads(operands) && !int8_conv(ctx)) return false;
  if (ctx.node().attr_int("group", 1) != 1) return false;
  if (ctx.node().op == "FusedConv") {
    const std::string activation = ctx.node().attr_string("activation", "");
    if (!activation.empty() && activation != "Relu") return false;
  }
  return true;
}

bool is_pointwise(const std::vector<WindowAxis>& axes) {
  return std::all_of(axes.begin(), axes.end(), [](const WindowAxis& a) {
    return a.kernel == 1 && a.stride == 1 && a.pad_begin == 0 && a.input == a.output;
  });
}

template <Isa kIsa, PackedOperands kOperands> bool supports_1x1(const PrepareContext& ctx) {
  return supports_conv_gemm(ctx, kIsa, kOperands) && is_pointwise(conv_axes(ctx));
}
template <Isa kIsa, PackedOperands kOperands> bool supports_im2col(const PrepareContext& ctx) {
  return supports_conv_gemm(ctx, kIsa, kOperands);
}

// Estimated cycles of the GEMM with `rows` on the micro-kernel's MR side and `cols` on its NR
// side: the padded tile work over a K of `depth`, at NR lanes of FMA per cycle (two FMAs a
// cycle of NR / 2 lanes), in the micro-kernel's time per row. Pixel rows add the pass that
// transposes C^T into Y, ~2 cycles an element: it decides where K is small (1x1 convs).
double gemm_cycles(const gemm::SgemmMicroKernelInfo& uk, int64_t rows, int64_t cols, int64_t depth) {
  return static_cast<double>(gemm::ceil_div(rows, uk.mr) * uk.mr) * uk.row_cost *
         static_cast<double>(gemm::ceil_div(cols, uk.nr) * uk.nr) * static_cast<double>(depth) / uk.nr;
}
double pixel_rows_cycles(const gemm::SgemmMicroKernelInfo& uk, int64_t pixels, int64_t filters, int64_t depth) {
  return gemm_cycles(uk, pixels, filters, depth) + 2.0 * static_cast<double>(pixels * filters);
}

template <Isa kIsa, PackedOperands kOperands>
std::unique_ptr<KernelState> prepare_conv_gemm(const PrepareContext& ctx) {
  auto s = std::make_unique<ConvGemmState>();
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  const std::vector<WindowAxis> axes = conv_axes(ctx);
  s->ah = axes[0];
  s->aw = axes[1];
  s->batch = x[0];
  s->channels = x[1];
  s->filters = w[0];
  s->pointwise = is_pointwise(axes);
  s->has_bias = ctx.has_input(2);
  s->has_residual = ctx.has_input(3);
  s->relu = ctx.node().attr_string("activation", "") == "Relu";
  s->padded_copy = s->ah.pad_begin + s->ah.pad_end + s->aw.pad_begin + s->aw.pad_end > 0;
  s->source_h = s->ah.input + s->ah.pad_begin + s->ah.pad_end;
  s->source_w = s->aw.input + s->aw.pad_begin + s->aw.pad_end;

  const int64_t k = s->channels * s->ah.kernel * s->aw.kernel;
  const int64_t pixels = s->ah.output * s->aw.output;
  const gemm::SgemmMicroKernelInfo* by_filters = gemm::gemm_microkernel(kIsa, kOperands, s->filters);
  const gemm::SgemmMicroKernelInfo* by_pixels = gemm::gemm_microkernel(kIsa, kOperands, pixels);
  s->pixel_rows =
      !s->pointwise && !gemm::is_quads(kOperands) && im2col_packer(by_pixels->mr, s->aw.stride, kOperands) &&
      pixel_rows_cycles(*by_pixels, pixels, s->filters, k) < gemm_cycles(*by_filters, s->filters, pixels, k);
  // W [M, C, kh, kw] is row-major A[M, K] with k = (c, kh, kw), the order im2col writes.
  const gemm::MatrixView weights = gemm::constant_matrix(*ctx.input(1).constant, kOperands, k, 1);
  s->set_packed(1);
  if constexpr (gemm::is_quads(kOperands)) {
    const float input_scale = ctx.node().attr_float("input_scale", 1.0f);
    s->inv_scale = 1.0f / input_scale;
    // Per filter: the columns of W^T [K, M].
    const Int8Columns q = quantize_int8_columns(weights.data, 1, k, k, s->filters);
    s->row_scale = int8_output_scales(input_scale, q.scales);
    s->row_offset = q.unsigned_offsets();
    s->plan = SgemmPlan(by_filters, s->filters, pixels, k);
    s->packed_w = gemm::AlignedFloats(s->plan.packed_a_floats());
    s->plan.pack_a({.row_stride = 1, .col_stride = s->filters, .s8 = q.values.data()}, s->packed_w.data());
    s->packed_floats = s->plan.packed_b_floats();
  } else if (s->pixel_rows) {
    s->plan = SgemmPlan(by_pixels, pixels, s->filters, k);
    s->packed_w = gemm::AlignedFloats(s->plan.packed_b_floats());
    s->plan.pack_b(weights.transposed(), s->packed_w.data());  // W^T
    s->packed_floats = s->plan.packed_a_floats();
    s->transposed_floats = static_cast<size_t>(gemm::ceil_div(pixels * s->filters, 16) * 16);
  } else {
    s->plan = SgemmPlan(by_filters, s->filters, pixels, k);
    s->packed_w = gemm::AlignedFloats(s->plan.packed_a_floats());
    s->plan.pack_a(weights, s->packed_w.data());
    s->packed_floats = s->plan.packed_b_floats();
  }
  const size_t copy_floats = s->padded_copy ? static_cast<size_t>(s->channels * s->source_h * s->source_w) : 0;
  s->scratch_bytes = (s->packed_floats + s->transposed_floats + copy_floats) * sizeof(float);
  return s;
}

// The image with its zero padding around each channel plane.
void copy_padded_channel(const ConvGemmState& s, const float* image, int64_t c, float* source) {
  const float* in = image + c * s.ah.input * s.aw.input;
  float* out = source + c * s.source_h * s.source_w;
  std::fill(out, out + s.ah.pad_begin * s.source_w, 0.0f);
  for (int64_t h = 0; h < s.ah.input; ++h) {
    float* row = out + (h + s.ah.pad_begin) * s.source_w;
    std::fill(row, row + s.aw.pad_begin, 0.0f);
    std::copy(in + h * s.aw.input, in + (h + 1) * s.aw.input, row + s.aw.pad_begin);
    std::fill(row + s.aw.pad_begin + s.aw.input, row + s.source_w, 0.0f);
  }
  std::fill(out + (s.ah.pad_begin + s.ah.input) * s.source_w, out + s.source_h * s.source_w, 0.0f);
}

// Where the rows k = 0, 1, ... of panel q go, one after another: a float32 row is NR words of
// one k step; the rows of a bf16 or int8 step (2 or 4) are staged in float32 and stored as its
// NR pair or quad words (a last step short of rows padded with zeros by finish()).
template <int NR, PackedOperands kOperands> class PanelRows {
  static constexpr int kRowsPerStep = kOperands == PackedOperands::kBf16Pairs ? 2 : gemm::is_quads(kOperands) ? 4 : 1;

 public:
  PanelRows(const ConvGemmState& s, int64_t q, float* packed) : s_(s), q_(q), packed_(packed) {}
  // Where the next row's NR values go.
  float* next() {
    if constexpr (kRowsPerStep == 1) {
      return next_step();
    } else {
      if (rows_ > 0 && rows_ % kRowsPerStep == 0) store_step();
      return stage_[rows_++ % kRowsPerStep];
    }
  }
  void finish() {
    if constexpr (kRowsPerStep > 1) {
      for (int64_t r = rows_ % kRowsPerStep; r > 0 && r < kRowsPerStep; ++r) std::fill(stage_[r], stage_[r] + NR, 0.0f);
      if (rows_ > 0) store_step();
    }
  }

 private:
  float* next_step() {
    const int64_t kc = s_.plan.kernel().kc;
    if (steps_ % kc == 0) {
      const int64_t kb = steps_ / kc;
      dst_ = packed_ + (s_.pixel_rows ? s_.plan.a_block_offset(q_, kb) : s_.plan.b_block_offset(q_, kb));
    } else {
      dst_ += NR;
    }
    ++steps_;
    return dst_;
  }
  void store_step() {
    if constexpr (kRowsPerStep == 2) {
      s_.plan.kernel().pack_pairs(stage_[0], stage_[1], NR, next_step());
    } else {
      const float* const rows[4] = {stage_[0], stage_[1], stage_[2], stage_[3]};
      s_.plan.kernel().pack_quads(rows, NR, s_.inv_scale, next_step());
    }
  }

  const ConvGemmState& s_;
  const int64_t q_;
  float* const packed_;
  float* dst_ = nullptr;
  int64_t steps_ = 0;  // steps stored
  int64_t rows_ = 0;   // rows handed out (bf16, int8)
  float stage_[kRowsPerStep][NR];
};

// Panel q of the im2col matrix of one image, packed (as a B panel, NR pixels wide; for pixel
// rows as an A panel of cols^T, MR pixels wide: the same layout): row k = (c, kh, kw) holds,
// for each of the panel's NR output pixels (oh, ow), source[c][oh * stride_h + kh * dil_h]
// [ow * stride_w + kw * dil_w] of the padded source, so every read is in bounds. The panel's
// pixels are a few runs along output rows; a run reads one source row at a step of stride_w,
// the same run for every k, moved by the tap's offset (in narrow panels, one offset per
// pixel). Columns past the end of N are zero (their columns of C are never stored; zeros
// keep stale scratch, NaN or denormal, out of the arithmetic).
// kStride: stride_w when 1 or 2 (vectorizable copies), else 0.
template <int NR, int kStride, PackedOperands kOperands>
void pack_im2col_panel(const ConvGemmState& s, const float* source, int64_t q, float* packed) {
  const WindowAxis& ah = s.ah;
  const WindowAxis& aw = s.aw;
  const int64_t stride = kStride ? kStride : aw.stride;
  const int64_t col0 = q * NR;
  const int64_t cols = std::min<int64_t>(NR, (s.pixel_rows ? s.plan.m() : s.plan.n()) - col0);
  struct Run {
    int64_t dst, src, length;
  };
  Run runs[NR];
  int num_runs = 0;
  for (int64_t i = 0; i < cols;) {
    const int64_t pixel = col0 + i;
    const int64_t oh = pixel / aw.output, ow = pixel % aw.output;
    const int64_t length = std::min(cols - i, aw.output - ow);
    runs[num_runs++] = {i, oh * ah.stride * s.source_w + ow * stride, length};
    i += length;
  }
  // The same pixels as one source offset each, for narrow panels (a few pixels of one or two
  // rows: short runs cost more in loop control than in copying).
  int64_t offsets[NR] = {};
  for (int r = 0; r < num_runs; ++r) {
    for (int64_t i = 0; i < runs[r].length; ++i) offsets[runs[r].dst + i] = runs[r].src + i * stride;
  }
  PanelRows<NR, kOperands> rows(s, q, packed);
  for (int64_t c = 0; c < s.channels; ++c) {
    const float* plane = source + c * s.source_h * s.source_w;
    for (int64_t kh = 0; kh < ah.kernel; ++kh) {
      for (int64_t kw = 0; kw < aw.kernel; ++kw) {
        float* dst = rows.next();
        const float* tap = plane + kh * ah.dilation * s.source_w + kw * aw.dilation;
        if constexpr (NR <= 16) {  // narrow panels (pixel rows): a gather of fixed length
          if (cols == NR) {
            for (int i = 0; i < NR; ++i) dst[i] = tap[offsets[i]];
          } else {
            for (int64_t i = 0; i < cols; ++i) dst[i] = tap[offsets[i]];
            for (int64_t i = cols; i < NR; ++i) dst[i] = 0.0f;
          }
          continue;
        }
        if (num_runs == 1 && cols == NR && kStride == 1) {  // the common case: a fixed-size copy
          const float* src = tap + runs[0].src;
          for (int i = 0; i < NR; ++i) dst[i] = src[i];
          continue;
        }
        for (int r = 0; r < num_runs; ++r) {
          const float* src = tap + runs[r].src;
          float* out = dst + runs[r].dst;
          for (int64_t i = 0; i < runs[r].length; ++i) out[i] = src[i * stride];
        }
        for (int64_t i = cols; i < NR; ++i) dst[i] = 0.0f;
      }
    }
  }
  rows.finish();
}

template <int NR, PackedOperands kOperands> PackPanelFn im2col_packer_for_stride(int64_t stride) {
  return stride == 1   ? pack_im2col_panel<NR, 1, kOperands>
         : stride == 2 ? pack_im2col_panel<NR, 2, kOperands>
                       : pack_im2col_panel<NR, 0, kOperands>;
}

template <PackedOperands kOperands> PackPanelFn im2col_packer_of_width(int width, int64_t stride) {
  switch (width) {
    case 6: return im2col_packer_for_stride<6, kOperands>(stride);
    case 8: return im2col_packer_for_stride<8, kOperands>(stride);
    case 12: return im2col_packer_for_stride<12, kOperands>(stride);
    case 16: return im2col_packer_for_stride<16, kOperands>(stride);
    case 32: return im2col_packer_for_stride<32, kOperands>(stride);
    default: return nullptr;
  }
}

PackPanelFn im2col_packer(int width, int64_t stride, PackedOperands operands) {
  switch (operands) {
    case PackedOperands::kBf16Pairs:
      return im2col_packer_of_width<PackedOperands::kBf16Pairs>(width, stride);
    case PackedOperands::kS8U8Quads:
      return im2col_packer_of_width<PackedOperands::kS8U8Quads>(width, stride);
    case PackedOperands::kF32:
      return im2col_packer_of_width<PackedOperands::kF32>(width, stride);
    default:
      return nullptr;  // (kU8S8Quads: the activations would be A)
  }
}

// Y[f][p] = act(C^T[p][f] + R[f][p]) for filters [f0, f1) of one image (pixel rows).
void transpose_out(const ConvGemmState& s, const float* ct, const float* residual, float* y, int64_t f0, int64_t f1) {
  const int64_t pixels = s.plan.m(), filters = s.plan.n();
  for (int64_t f = f0; f < f1; ++f) {
    float* out = y + f * pixels;
    const float* res = residual ? residual + f * pixels : nullptr;
    for (int64_t p = 0; p < pixels; ++p) {
      float v = ct[p * filters + f];
      if (res) v += res[p];
      out[p] = s.relu ? std::max(v, 0.0f) : v;
    }
  }
}

void run_conv_gemm(const RunContext& ctx) {
  const auto& s = ctx.state_as<ConvGemmState>();
  const SgemmPlan& plan = s.plan;
  const float* x = ctx.inputs[0].as<const float>();
  const float* residual = s.has_residual ? ctx.inputs[3].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  float* packed_cols = static_cast<float*>(ctx.scratch);
  float* transposed = packed_cols + s.packed_floats;
  float* padded = transposed + s.transposed_floats;
  const int64_t in_image = s.channels * s.ah.input * s.aw.input;
  const int64_t out_image = plan.m() * plan.n();
  const PackPanelFn pack_panel =
      im2col_packer(s.pixel_rows ? plan.kernel().mr : plan.kernel().nr, s.aw.stride, plan.kernel().operands);

  gemm::SgemmEpilogue ep;
  const float* bias = s.has_bias ? ctx.inputs[2].as<const float>() : nullptr;
  if (s.pixel_rows) {
    ep.col_shift = bias;  // residual and ReLU come in transpose_out
  } else {
    ep.row_shift = bias;
    ep.ld_residual = plan.n();
    ep.relu = s.relu;
  }
  if (!s.row_scale.empty()) {
    ep.row_scale = s.row_scale.data();
    ep.row_offset = s.row_offset.data();
  }
  // With one row of macro tiles, every tile has B panels of its own: it packs them itself,
  // just before using them (still in its core's cache, and no barrier between).
  const bool fused = !s.pixel_rows && plan.m_blocks() == 1;
  const int64_t panels = s.pixel_rows ? plan.a_panels() : plan.b_panels();
  const int team = plan.small() ? 1 : ctx.threads;
  for (int64_t image = 0; image < s.batch; ++image) {
    const float* x_image = x + image * in_image;
    if (s.padded_copy) {
      parallel_for(team, s.channels, [&](int64_t c) { copy_padded_channel(s, x_image, c, padded); });
    }
    const float* source = s.padded_copy ? padded : x_image;
    auto pack = [&](int64_t q) {
      if (s.pointwise) {
        plan.pack_b_panel({source, plan.n(), 1, nullptr, nullptr, s.inv_scale}, q, packed_cols);
      } else {
        pack_panel(s, source, q, packed_cols);
      }
    };
    if (!fused) parallel_for(team, panels, pack);
    const float* image_residual = residual ? residual + image * out_image : nullptr;
    float* y_image = y + image * out_image;
    if (s.pixel_rows) {
      parallel_for(team, plan.tiles(),
                   [&](int64_t t) { plan.compute_tile(t, packed_cols, s.packed_w.data(), transposed, plan.n(), ep); });
      // C^T is whole once the loop above returns.
      parallel_for(team, gemm::ceil_div(plan.n(), 16), [&](int64_t block) {
        const int64_t f = block * 16;
        transpose_out(s, transposed, image_residual, y_image, f, std::min(plan.n(), f + 16));
      });
      continue;
    }
    gemm::SgemmEpilogue image_ep = ep;
    image_ep.residual = image_residual;
    parallel_for(team, plan.tiles(), [&](int64_t t) {
      if (fused) {
        const auto [first, end] = plan.tile_b_panels(t);
        for (int64_t q = first; q < end; ++q) pack(q);
      }
      plan.compute_tile(t, s.packed_w.data(), packed_cols, y_image, plan.n(), image_ep);
    });
  }
}

// Kernels per ISA and packed operands; the 1x1 variant outranks im2col where both apply, and
// bf16 and int8 above float32 (their kernels support a node only at their precision).
constexpr int kIm2colPriority = 10, kPointwisePriority = 20, kBf16Bonus = 1, kInt8Bonus = 1;

#define OMNI_CONV_GEMM_KERNEL(op_type, id, variant, dtype, operands, rank, suffix, isa)          \
  OMNI_REGISTER_KERNEL(id##_##variant##_##dtype##_##suffix,                                      \
                       {.op = op_type,                                                           \
                        .name = #id "_" #dtype "_" #variant "_gemm_" #suffix,                    \
                        .priority = rank,                                                        \
                        .prepare = prepare_conv_gemm<isa, operands>,                             \
                        .run = run_conv_gemm,                                                    \
                        .supports = supports_##variant<isa, operands>})
#define OMNI_CONV_GEMM_KERNELS(dtype, operands, bonus, suffix, isa)                                        \
  OMNI_CONV_GEMM_KERNEL("Conv", conv, 1x1, dtype, operands, kPointwisePriority + bonus, suffix, isa);      \
  OMNI_CONV_GEMM_KERNEL("Conv", conv, im2col, dtype, operands, kIm2colPriority + bonus, suffix, isa);      \
  OMNI_CONV_GEMM_KERNEL("FusedConv", fused_conv, 1x1, dtype, operands, kPointwisePriority + bonus, suffix, \
                        isa);                                                                              \
  OMNI_CONV_GEMM_KERNEL("FusedConv", fused_conv, im2col, dtype, operands, kIm2colPriority + bonus, suffix, isa)

#if defined(__x86_64__)
OMNI_CONV_GEMM_KERNELS(f32, PackedOperands::kF32, 0, avx2, Isa::kAvx2);
OMNI_CONV_GEMM_KERNELS(f32, PackedOperands::kF32, 0, avx512, Isa::kAvx512);
OMNI_CONV_GEMM_KERNELS(bf16, PackedOperands::kBf16Pairs, kBf16Bonus, avx2, Isa::kAvx2);
OMNI_CONV_GEMM_KERNELS(bf16, PackedOperands::kBf16Pairs, kBf16Bonus, avx512, Isa::kAvx512);
OMNI_CONV_GEMM_KERNELS(qs8, PackedOperands::kS8U8Quads, kInt8Bonus, avx512, Isa::kAvx512);
#endif
#if defined(__aarch64__)
OMNI_CONV_GEMM_KERNELS(f32, PackedOperands::kF32, 0, neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels
