// Reference Attention (see graph/ops/attention.cpp): for each batch n, head h and query i,
// the scores of all keys j (scale * dot + mask), their softmax (max subtracted, sum in double)
// and the softmax-weighted sum of the values. One row of scores lives in scratch.
#include <cmath>
#include <limits>

#include "omni/kernels/broadcast.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct AttentionState : KernelState {
  int64_t seq_q = 0, seq_k = 0, batch = 0, heads = 1, key_dim = 0, value_dim = 0;
  float scale = 1.0f;
  bool has_mask = false;
  std::vector<int64_t> mask_strides;  // along [batch * heads, seq_q, seq_k]
};

std::unique_ptr<KernelState> prepare_attention(const PrepareContext& ctx) {
  auto s = std::make_unique<AttentionState>();
  const graph::Shape& q = ctx.input(0).shape;
  const graph::Shape& k = ctx.input(1).shape;
  const graph::Shape& v = ctx.input(2).shape;
  s->heads = ctx.node().attr_int("num_heads", 1);
  ctx.require(s->heads >= 1 && q.size() == 3 && q[2] % s->heads == 0 && v[2] % s->heads == 0,
              "needs Q, K, V of [seq, batch, heads * dim]");
  s->seq_q = q[0];
  s->batch = q[1];
  s->seq_k = k[0];
  s->key_dim = q[2] / s->heads;
  s->value_dim = v[2] / s->heads;
  s->scale = ctx.node().attr_float("scale", 1.0f / std::sqrt(static_cast<float>(s->key_dim)));
  s->has_mask = ctx.has_input(3);
  if (s->has_mask) s->mask_strides = broadcast_strides(ctx.input(3).shape, {s->batch * s->heads, s->seq_q, s->seq_k});
  s->scratch_bytes = static_cast<size_t>(s->seq_k) * sizeof(float);
  return s;
}

void run_attention(const RunContext& ctx) {
  const auto& s = ctx.state_as<AttentionState>();
  const float* q = ctx.inputs[0].as<const float>();
  const float* k = ctx.inputs[1].as<const float>();
  const float* v = ctx.inputs[2].as<const float>();
  const float* mask = s.has_mask ? ctx.inputs[3].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  float* scores = static_cast<float*>(ctx.scratch);
  const int64_t qk_row = s.heads * s.key_dim;  // Q's and K's embedding size
  const int64_t v_row = s.heads * s.value_dim;
  for (int64_t n = 0; n < s.batch; ++n) {
    for (int64_t h = 0; h < s.heads; ++h) {
      const int64_t b = n * s.heads + h;
      for (int64_t i = 0; i < s.seq_q; ++i) {
        const float* qi = q + (i * s.batch + n) * qk_row + h * s.key_dim;
        float max = -std::numeric_limits<float>::infinity();
        for (int64_t j = 0; j < s.seq_k; ++j) {
          const float* kj = k + (j * s.batch + n) * qk_row + h * s.key_dim;
          double dot = 0.0;
          for (int64_t d = 0; d < s.key_dim; ++d) dot += static_cast<double>(qi[d]) * kj[d];
          float score = s.scale * static_cast<float>(dot);
          if (mask) score += mask[b * s.mask_strides[0] + i * s.mask_strides[1] + j * s.mask_strides[2]];
          scores[j] = score;
          max = std::fmax(max, score);
        }
        double sum = 0.0;
        for (int64_t j = 0; j < s.seq_k; ++j) {
          scores[j] = std::exp(scores[j] - max);
          sum += scores[j];
        }
        float* yi = y + (i * s.batch + n) * v_row + h * s.value_dim;
        for (int64_t e = 0; e < s.value_dim; ++e) {
          double acc = 0.0;
          for (int64_t j = 0; j < s.seq_k; ++j) acc += static_cast<double>(scores[j]) * v[(j * s.batch + n) * v_row + h * s.value_dim + e];
          yi[e] = static_cast<float>(acc / sum);
        }
      }
    }
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(attention_ref, {.op = "Attention", .name = "ref", .prepare = prepare_attention, .run = run_attention});

}  // namespace omni::kernels
