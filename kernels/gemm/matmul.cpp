// MatMul (numpy semantics: batch dims broadcast, 1-D operands promoted) as packed SGEMM.
// A constant B (the weights) is packed once at load, one packed matrix per B batch; a runtime
// B is packed per run into the arena scratch. When B has no batch dims the batches of A are
// rows of one taller GEMM ([batch * M, K] x [K, N]): one plan, more tiles to share out.
// Otherwise every output batch is its own GEMM; packing and tiles of all batches are split
// over the threads together.
#include <algorithm>

#include "constant_matrix.h"
#include "omni/kernels/broadcast.h"
#include "omni/kernels/cpu_features.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"
#include "sgemm.h"

namespace omni::kernels {
namespace {

using gemm::SgemmPlan;

struct MatMulState : KernelState {
  SgemmPlan plan;  // one batch (or all of them, folded into M)
  int64_t m = 1, k = 1, n = 1;
  // Per GEMM: where its A starts, which B matrix it reads (index into B's batches).
  std::vector<int64_t> a_offset, b_index;
  int64_t b_matrices = 1;
  gemm::AlignedFloats packed_b;  // all B matrices when B is constant
  bool b_constant = false;
};

using gemm::PackedOperands;

template <Isa kIsa, PackedOperands kOperands> bool supports_matmul(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !gemm::gemm_microkernel(kIsa, kOperands, 1)) return false;
  if (!gemm::serves(kOperands, ctx.precision())) return false;
  return ctx.input(0).dtype == DType::kFloat32 && ctx.input(1).dtype == DType::kFloat32;
}

template <Isa kIsa, PackedOperands kOperands> std::unique_ptr<KernelState> prepare_matmul(const PrepareContext& ctx) {
  auto s = std::make_unique<MatMulState>();
  const graph::Shape& a = ctx.input(0).shape;
  const graph::Shape& b = ctx.input(1).shape;
  s->m = a.size() >= 2 ? a[a.size() - 2] : 1;
  s->k = a.back();
  s->n = b.size() >= 2 ? b.back() : 1;
  const graph::Shape batch_a(a.begin(), a.end() - static_cast<std::ptrdiff_t>(std::min<size_t>(2, a.size())));
  const graph::Shape batch_b(b.begin(), b.end() - static_cast<std::ptrdiff_t>(std::min<size_t>(2, b.size())));
  const graph::Shape batch = graph::broadcast_shapes(batch_a, batch_b);
  s->b_matrices = graph::numel(batch_b);

  int64_t gemm_m = s->m;
  if (s->b_matrices == 1 && batch_a == batch) {
    gemm_m = s->m * graph::numel(batch);  // A's batches are consecutive rows
    s->a_offset = {0};
    s->b_index = {0};
  } else {
    // Output batch i reads A batch in[0] and B batch in[1] (broadcast dims repeat them).
    Broadcast<2>({batch_a, batch_b}, batch).run([&](int64_t, const std::array<int64_t, 2>& in) {
      s->a_offset.push_back(in[0] * s->m * s->k);
      s->b_index.push_back(in[1]);
    });
  }
  s->plan = SgemmPlan(gemm::gemm_microkernel(kIsa, kOperands, gemm_m), gemm_m, s->n, s->k);

  const size_t b_floats = s->plan.packed_b_floats();
  s->b_constant = ctx.input(1).is_constant();
  if (s->b_constant) {
    s->packed_b = gemm::AlignedFloats(b_floats * static_cast<size_t>(s->b_matrices));
    for (int64_t i = 0; i < s->b_matrices; ++i) {
      s->plan.pack_b(gemm::constant_matrix(*ctx.input(1).constant, kOperands, s->n, 1, i * s->k * s->n),
                     s->packed_b.data() + static_cast<size_t>(i) * b_floats);
    }
    s->set_packed(1);
  }
  const size_t gemms = s->a_offset.size();
  s->scratch_bytes =
      (s->plan.packed_a_floats() * gemms + (s->b_constant ? 0 : b_floats * static_cast<size_t>(s->b_matrices))) *
      sizeof(float);
  return s;
}

void run_matmul(const RunContext& ctx) {
  const auto& s = ctx.state_as<MatMulState>();
  const SgemmPlan& plan = s.plan;
  const float* a = ctx.inputs[0].as<const float>();
  const float* b = ctx.inputs[1].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t gemms = static_cast<int64_t>(s.a_offset.size());
  const size_t a_floats = plan.packed_a_floats(), b_floats = plan.packed_b_floats();
  float* packed_a = static_cast<float*>(ctx.scratch);
  float* packed_b_run = packed_a + a_floats * static_cast<size_t>(gemms);
  const float* packed_b = s.b_constant ? s.packed_b.data() : packed_b_run;
  const int64_t a_panels = plan.a_panels(), b_panels = plan.b_panels(), tiles = plan.tiles();
  const gemm::SgemmEpilogue ep;

  const bool small = plan.small() && gemms == 1;
  const int team = small ? 1 : ctx.threads;
  parallel_for(team, gemms * a_panels, [&](int64_t i) {
    const int64_t g = i / a_panels;
    plan.pack_a_panel({a + s.a_offset[static_cast<size_t>(g)], s.k, 1}, i % a_panels,
                      packed_a + static_cast<size_t>(g) * a_floats);
  });
  if (!s.b_constant) {
    parallel_for(team, s.b_matrices * b_panels, [&](int64_t i) {
      const int64_t g = i / b_panels;
      plan.pack_b_panel({b + g * s.k * s.n, s.n, 1}, i % b_panels, packed_b_run + static_cast<size_t>(g) * b_floats);
    });
  }
  parallel_for(team, gemms * tiles, [&](int64_t i) {
    const size_t g = static_cast<size_t>(i / tiles);
    plan.compute_tile(i % tiles, packed_a + g * a_floats, packed_b + static_cast<size_t>(s.b_index[g]) * b_floats,
                      y + static_cast<int64_t>(g) * plan.m() * s.n, s.n, ep);
  });
}

// bf16 above float32: its kernels support a node only at Precision::kBf16.
constexpr int kPackedPriority = 10, kBf16Priority = 11;

#define OMNI_MATMUL_KERNEL(dtype, operands, rank, suffix, isa)                                 \
  OMNI_REGISTER_KERNEL(matmul_##dtype##_packed_##suffix, {.op = "MatMul",                          \
                                                          .name = "matmul_" #dtype "_packed_" #suffix, \
                                                          .priority = rank,                        \
                                                          .prepare = prepare_matmul<isa, operands>, \
                                                          .run = run_matmul,                       \
                                                          .supports = supports_matmul<isa, operands>})

#if defined(__x86_64__)
OMNI_MATMUL_KERNEL(f32, PackedOperands::kF32, kPackedPriority, avx2, Isa::kAvx2);
OMNI_MATMUL_KERNEL(f32, PackedOperands::kF32, kPackedPriority, avx512, Isa::kAvx512);
OMNI_MATMUL_KERNEL(bf16, PackedOperands::kBf16Pairs, kBf16Priority, avx2, Isa::kAvx2);
OMNI_MATMUL_KERNEL(bf16, PackedOperands::kBf16Pairs, kBf16Priority, avx512, Isa::kAvx512);
#endif
#if defined(__aarch64__)
OMNI_MATMUL_KERNEL(f32, PackedOperands::kF32, kPackedPriority, neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels
