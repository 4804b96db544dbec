// SIMD fused multi-head Attention (graph/ops/attention.cpp; the tiles are in simd/attention.h).
// run(): first K^T of every (batch, head) is packed into the scratch ([key_dim][kt_stride],
// zero-padded to whole key tiles), then the (batch, head, query tile) tasks are shared over
// the threads. Every task writes only its own rows of Y, so the thread count changes nothing.
#include "simd/attention.h"

#include <algorithm>
#include <cmath>

#include "omni/kernels/broadcast.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"

namespace omni::kernels::simd {

#if defined(__x86_64__)
extern const AttentionOps attention_avx2, attention_avx512;
#elif defined(__aarch64__)
extern const AttentionOps attention_neon;
#endif

const AttentionOps* attention_ops(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
      return &attention_avx2;
    case Isa::kAvx512:
      return &attention_avx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
      return &attention_neon;
#endif
    default:
      return nullptr;
  }
}

namespace {

struct SimdAttentionState : KernelState {
  const AttentionOps* ops = nullptr;
  AttentionShape shape;
  int64_t query_tiles = 0;
  bool has_mask = false;
};

template <Isa kIsa>
bool supports_attention(const PrepareContext& ctx) {
  return ctx.isa() == kIsa && attention_ops(kIsa) != nullptr;  // float32 is all the op takes
}

template <Isa kIsa>
std::unique_ptr<KernelState> prepare_attention(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdAttentionState>();
  const graph::Shape& q = ctx.input(0).shape;
  const graph::Shape& k = ctx.input(1).shape;
  const graph::Shape& v = ctx.input(2).shape;
  AttentionShape& a = s->shape;
  a.heads = ctx.node().attr_int("num_heads", 1);
  ctx.require(a.heads >= 1 && q.size() == 3 && q[2] % a.heads == 0 && v[2] % a.heads == 0,
              "needs Q, K, V of [seq, batch, heads * dim]");
  a.seq_q = q[0];
  a.batch = q[1];
  a.seq_k = k[0];
  a.key_dim = q[2] / a.heads;
  a.value_dim = v[2] / a.heads;
  a.scale = ctx.node().attr_float("scale", 1.0f / std::sqrt(static_cast<float>(a.key_dim)));
  a.kt_stride = (a.seq_k + kKeyTile - 1) / kKeyTile * kKeyTile;
  s->has_mask = ctx.has_input(3);
  if (s->has_mask) {
    const std::vector<int64_t> strides = broadcast_strides(ctx.input(3).shape, {a.batch * a.heads, a.seq_q, a.seq_k});
    std::copy(strides.begin(), strides.end(), a.mask_strides);
  }
  s->ops = attention_ops(kIsa);
  s->query_tiles = (a.seq_q + kQueryTile - 1) / kQueryTile;
  s->scratch_bytes = static_cast<size_t>(a.batch * a.heads * a.key_dim * a.kt_stride) * sizeof(float);
  return s;
}

void run_attention(const RunContext& ctx) {
  const auto& st = ctx.state_as<SimdAttentionState>();
  AttentionShape s = st.shape;
  s.mask = st.has_mask ? ctx.inputs[3].as<const float>() : nullptr;
  const float* q = ctx.inputs[0].as<const float>();
  const float* k = ctx.inputs[1].as<const float>();
  const float* v = ctx.inputs[2].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  float* kt = static_cast<float*>(ctx.scratch);
  const int64_t heads = s.batch * s.heads, qk_row = s.heads * s.key_dim;
  const int64_t head_floats = s.key_dim * s.kt_stride;
  const double flops =
      4.0 * static_cast<double>(heads * s.seq_q * s.seq_k) * static_cast<double>(s.key_dim + s.value_dim);
  const int team = flops < 1e6 ? 1 : ctx.threads;
  // K^T row d of head (n, h): the keys' dim d, then zeros to the whole tile.
  parallel_for(team, heads * s.key_dim, [&](int64_t row) {
    const int64_t b = row / s.key_dim, d = row % s.key_dim;
    const int64_t n = b / s.heads, h = b % s.heads;
    float* out = kt + b * head_floats + d * s.kt_stride;
    const float* in = k + n * qk_row + h * s.key_dim + d;
    for (int64_t j = 0; j < s.seq_k; ++j) out[j] = in[j * s.batch * qk_row];
    std::fill(out + s.seq_k, out + s.kt_stride, 0.0f);
  });
  parallel_for(team, heads * st.query_tiles, [&](int64_t task) {
    const int64_t b = task / st.query_tiles, i0 = task % st.query_tiles * kQueryTile;
    st.ops->query_tile(s, q, kt + b * head_floats, v, y, b / s.heads, b % s.heads, i0,
                       std::min(kQueryTile, s.seq_q - i0));
  });
}

constexpr int kSimdPriority = 10;

#define OMNI_SIMD_ATTENTION_KERNEL(suffix, isa)                                          \
  OMNI_REGISTER_KERNEL(attention_simd_##suffix, {.op = "Attention",                      \
                                                 .name = "attention_f32_flash_" #suffix, \
                                                 .priority = kSimdPriority,              \
                                                 .prepare = prepare_attention<isa>,      \
                                                 .run = run_attention,                   \
                                                 .supports = supports_attention<isa>})

#if defined(__x86_64__)
OMNI_SIMD_ATTENTION_KERNEL(avx2, Isa::kAvx2);
OMNI_SIMD_ATTENTION_KERNEL(avx512, Isa::kAvx512);
#elif defined(__aarch64__)
OMNI_SIMD_ATTENTION_KERNEL(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels::simd
