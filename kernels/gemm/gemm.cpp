// Gemm (Y = alpha * A' * B' + beta * C) as packed SGEMM. A constant operand (B, the weights,
// as a rule) is packed once at load; the other is packed per run into the arena scratch. Both
// transposes are strides of the packing. alpha and C are the GEMM's epilogue:
//   C [M, N]            residual, scaled by beta
//   C [N] or [1, N]     per-column shift (beta * C in scratch when beta != 1)
//   C [M, 1], scalar    per-row shift beta * C[m] (in scratch)
//   alpha != 1          per-row scale (a vector of alpha, made at load)
// Supports float32 on an ISA with an SGEMM micro-kernel; otherwise the reference runs. At
// Precision::kBf16 the bf16 micro-kernels multiply (operands rounded as they are packed); at
// Precision::kInt8 (kernels::int8_gemm) the int8 ones: B quantized per column at load, A
// quantized with the node's input_scale as it is packed, alpha and the scales one per-column
// factor of the int32 sums. The forms are one template over the packed operands.
#include <algorithm>

#include "constant_matrix.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/quantize.h"
#include "omni/kernels/registry.h"
#include "sgemm.h"

namespace omni::kernels {
namespace {

using gemm::MatrixView;
using gemm::SgemmPlan;

enum class BiasKind { kNone, kMatrix, kColumns, kRows };

struct GemmState : KernelState {
  SgemmPlan plan;
  MatrixView a, b;  // strides only; the data pointer is filled in at run time
  gemm::AlignedFloats packed_a, packed_b;  // for constant operands
  bool a_constant = false, b_constant = false;
  std::vector<float> alpha_rows;  // [M] when alpha != 1
  float beta = 1.0f;
  BiasKind bias = BiasKind::kNone;
  int64_t c_row_stride = 0;  // for kRows: C[m * c_row_stride]
  size_t pack_floats = 0;    // scratch floats for what is packed per run
  // int8: -128 x each column's sum of quantized B (taking back A's +128), and
  // int8_output_scales (alpha included).
  std::vector<int32_t> col_offset;
  std::vector<float> col_scale;
};

using gemm::PackedOperands;

template <Isa kIsa, PackedOperands kOperands> bool supports_gemm(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !gemm::gemm_microkernel(kIsa, kOperands, 1)) return false;
  if (!gemm::serves(kOperands, ctx.precision())) return false;
  if (kOperands == PackedOperands::kU8S8Quads && !int8_gemm(ctx)) return false;
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i) && ctx.input(i).dtype != DType::kFloat32) return false;
  }
  return ctx.input(0).shape.size() == 2 && ctx.input(1).shape.size() == 2;
}

// int8: B quantized per column and packed, A's inv_scale, and the epilogue's per-column
// offset and scale (alpha in the scale).
void pack_int8_b(const PrepareContext& ctx, GemmState& s, float alpha) {
  const float input_scale = ctx.node().attr_float("input_scale", 1.0f);
  s.a.inv_scale = 1.0f / input_scale;
  const Int8Columns q =
      quantize_int8_columns(ctx.input(1).constant->as<float>(), s.b.row_stride, s.b.col_stride, s.plan.k(), s.plan.n());
  s.col_scale = int8_output_scales(input_scale, q.scales, alpha);
  s.col_offset = q.unsigned_offsets();
  s.alpha_rows.clear();
  s.plan.pack_b({.row_stride = s.plan.n(), .s8 = q.values.data()}, s.packed_b.data());
}

template <Isa kIsa, PackedOperands kOperands> std::unique_ptr<KernelState> prepare_gemm(const PrepareContext& ctx) {
  auto s = std::make_unique<GemmState>();
  const graph::Node& node = ctx.node();
  const graph::Shape& a = ctx.input(0).shape;
  const graph::Shape& b = ctx.input(1).shape;
  const bool trans_a = node.attr_int("transA", 0) != 0;
  const bool trans_b = node.attr_int("transB", 0) != 0;
  const float alpha = node.attr_float("alpha", 1.0f);
  s->beta = node.attr_float("beta", 1.0f);
  const int64_t m = trans_a ? a[1] : a[0];
  const int64_t k = trans_a ? a[0] : a[1];
  const int64_t n = trans_b ? b[0] : b[1];
  s->plan = SgemmPlan(gemm::gemm_microkernel(kIsa, kOperands, m), m, n, k);
  s->a = trans_a ? MatrixView{nullptr, 1, a[1]} : MatrixView{nullptr, a[1], 1};
  s->b = trans_b ? MatrixView{nullptr, 1, b[1]} : MatrixView{nullptr, b[1], 1};
  if (alpha != 1.0f) s->alpha_rows.assign(static_cast<size_t>(m), alpha);

  s->a_constant = ctx.input(0).is_constant();
  s->b_constant = ctx.input(1).is_constant();
  if (s->a_constant) {  // never for int8 (int8_gemm: A is the activations)
    s->packed_a = gemm::AlignedFloats(s->plan.packed_a_floats());
    s->plan.pack_a(gemm::constant_matrix(*ctx.input(0).constant, kOperands, s->a.row_stride, s->a.col_stride),
                   s->packed_a.data());
    s->set_packed(0);
  }
  if (s->b_constant) {
    s->packed_b = gemm::AlignedFloats(s->plan.packed_b_floats());
    if constexpr (kOperands == PackedOperands::kU8S8Quads) {
      pack_int8_b(ctx, *s, alpha);
    } else {
      s->plan.pack_b(gemm::constant_matrix(*ctx.input(1).constant, kOperands, s->b.row_stride, s->b.col_stride),
                     s->packed_b.data());
    }
    s->set_packed(1);
  }
  s->pack_floats = (s->a_constant ? 0 : s->plan.packed_a_floats()) + (s->b_constant ? 0 : s->plan.packed_b_floats());

  size_t bias_floats = 0;
  if (ctx.has_input(2)) {
    // C broadcasts to [M, N] (shape inference checked): find along which dims it varies.
    const graph::Shape& c = ctx.input(2).shape;
    const int64_t c_rows = c.size() == 2 ? c[0] : 1;
    const int64_t c_cols = c.empty() ? 1 : c.back();
    if (c_cols == n && n != 1) {
      s->bias = c_rows == m && m != 1 ? BiasKind::kMatrix : BiasKind::kColumns;
      if (s->bias == BiasKind::kColumns && s->beta != 1.0f) bias_floats = static_cast<size_t>(n);
    } else {
      s->bias = BiasKind::kRows;
      s->c_row_stride = c_rows == 1 ? 0 : 1;
      bias_floats = static_cast<size_t>(m);
    }
  }
  s->scratch_bytes = (s->pack_floats + bias_floats) * sizeof(float);
  return s;
}

void run_gemm(const RunContext& ctx) {
  const auto& s = ctx.state_as<GemmState>();
  float* scratch = static_cast<float*>(ctx.scratch);
  float* bias_scratch = scratch + s.pack_floats;
  const int64_t m = s.plan.m(), n = s.plan.n();

  gemm::SgemmEpilogue ep;
  ep.row_scale = s.alpha_rows.empty() ? nullptr : s.alpha_rows.data();
  if (!s.col_scale.empty()) {
    ep.col_offset = s.col_offset.data();
    ep.col_scale = s.col_scale.data();
  }
  const float* c = s.bias == BiasKind::kNone ? nullptr : ctx.inputs[2].as<const float>();
  switch (s.bias) {
    case BiasKind::kNone: break;
    case BiasKind::kMatrix:
      ep.residual = c;
      ep.ld_residual = n;
      ep.residual_scale = s.beta;
      break;
    case BiasKind::kColumns:
      if (s.beta != 1.0f) {
        for (int64_t j = 0; j < n; ++j) bias_scratch[j] = s.beta * c[j];
        c = bias_scratch;
      }
      ep.col_shift = c;
      break;
    case BiasKind::kRows:
      for (int64_t i = 0; i < m; ++i) bias_scratch[i] = s.beta * c[i * s.c_row_stride];
      ep.row_shift = bias_scratch;
      break;
  }
  MatrixView a = s.a, b = s.b;
  a.data = ctx.inputs[0].as<const float>();
  b.data = ctx.inputs[1].as<const float>();
  gemm::sgemm(s.plan, a, s.a_constant ? s.packed_a.data() : nullptr, b, s.b_constant ? s.packed_b.data() : nullptr,
              ctx.outputs[0].as<float>(), n, ep, scratch, ctx.threads);
}

// bf16 and int8 above float32: their kernels support a node only at their precision.
constexpr int kPackedPriority = 10, kBf16Priority = 11, kInt8Priority = 11;

#define OMNI_GEMM_KERNEL(dtype, operands, rank, suffix, isa)                            \
  OMNI_REGISTER_KERNEL(gemm_##dtype##_packed_##suffix, {.op = "Gemm",                        \
                                                        .name = "gemm_" #dtype "_packed_" #suffix, \
                                                        .priority = rank,                    \
                                                        .prepare = prepare_gemm<isa, operands>, \
                                                        .run = run_gemm,                     \
                                                        .supports = supports_gemm<isa, operands>})

#if defined(__x86_64__)
OMNI_GEMM_KERNEL(f32, PackedOperands::kF32, kPackedPriority, avx2, Isa::kAvx2);
OMNI_GEMM_KERNEL(f32, PackedOperands::kF32, kPackedPriority, avx512, Isa::kAvx512);
OMNI_GEMM_KERNEL(bf16, PackedOperands::kBf16Pairs, kBf16Priority, avx2, Isa::kAvx2);
OMNI_GEMM_KERNEL(bf16, PackedOperands::kBf16Pairs, kBf16Priority, avx512, Isa::kAvx512);
OMNI_GEMM_KERNEL(qs8, PackedOperands::kU8S8Quads, kInt8Priority, avx512, Isa::kAvx512);
#endif
#if defined(__aarch64__)
OMNI_GEMM_KERNEL(f32, PackedOperands::kF32, kPackedPriority, neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels
