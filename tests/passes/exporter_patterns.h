// Subgraphs exactly as PyTorch 1.13's ONNX exporter emits them (node for node, operand order
// included; read from exports of nn.Linear, nn.LayerNorm at opset 13, nn.GELU and
// nn.MultiheadAttention), for the pass tests to build models from.
#pragma once

#include <cmath>
#include <string>

#include "pass_test_util.h"

namespace omni::testing {

// nn.Linear on a rank-3 input: MatMul(x, W^T as a constant [in, out]), then Add(bias, .).
inline ValueId exported_linear(GraphMaker& m, ValueId x, int64_t in, int64_t out, const std::string& p, uint32_t seed) {
  const ValueId w = m.random_constant(p + ".weight_t", {in, out}, seed, -0.5f, 0.5f);
  const ValueId b = m.random_constant(p + ".bias", {out}, seed + 1);
  const ValueId mm = m.node("MatMul", {x, w}, p + "/MatMul_output_0");
  return m.node("Add", {b, mm}, p + "/Add_output_0");
}

// nn.LayerNorm(d) at opset 13-16.
inline ValueId exported_layer_norm(GraphMaker& m, ValueId x, int64_t d, const std::string& p, uint32_t seed) {
  const graph::Attributes last = {{"axes", std::vector<int64_t>{-1}}};
  const ValueId mean = m.node("ReduceMean", {x}, p + "/ReduceMean_output_0", last);
  const ValueId sub = m.node("Sub", {x, mean}, p + "/Sub_output_0");
  const ValueId pow = m.node("Pow", {sub, m.scalar(p + "/Constant_output_0", 2.0f)}, p + "/Pow_output_0");
  const ValueId var = m.node("ReduceMean", {pow}, p + "/ReduceMean_1_output_0", last);
  const ValueId add = m.node("Add", {var, m.scalar(p + "/Constant_1_output_0", 9.999999747378752e-06f)}, p + "/Add_output_0");
  const ValueId sqrt = m.node("Sqrt", {add}, p + "/Sqrt_output_0");
  const ValueId div = m.node("Div", {sub, sqrt}, p + "/Div_output_0");
  const ValueId mul = m.node("Mul", {div, m.random_constant(p + ".weight", {d}, seed, 0.5f, 1.5f)}, p + "/Mul_output_0");
  return m.node("Add", {mul, m.random_constant(p + ".bias", {d}, seed + 1)}, p + "/Add_1_output_0");
}

// nn.GELU() (approximate='none').
inline ValueId exported_gelu(GraphMaker& m, ValueId x, const std::string& p) {
  const ValueId div = m.node("Div", {x, m.scalar(p + "/Constant_output_0", 1.4142135381698608f)}, p + "/Div_output_0");
  const ValueId erf = m.node("Erf", {div}, p + "/Erf_output_0");
  const ValueId add = m.node("Add", {erf, m.scalar(p + "/Constant_1_output_0", 1.0f)}, p + "/Add_output_0");
  const ValueId mul = m.node("Mul", {x, add}, p + "/Mul_output_0");
  return m.node("Mul", {mul, m.scalar(p + "/Constant_2_output_0", 0.5f)}, p + "/Mul_1_output_0");
}

struct AttentionDims {
  int64_t seq_q = 5, seq_k = 5, batch = 2, embed = 8, heads = 2;
  int64_t head_dim() const { return embed / heads; }
};

// The core of nn.MultiheadAttention's forward on projected q [L, N, E], k, v [S, N, E]:
// head split, q / sqrt(d), MatMul with k^T, [the baddbmm of a mask: scores * 1.0 + mask * 1.0],
// Softmax, MatMul with v, Transpose back. Returns the [L, N * H, d] Transpose output.
inline ValueId exported_attention_core(GraphMaker& m, ValueId q, ValueId k, ValueId v, const AttentionDims& a,
                                       const std::string& p, ValueId mask = graph::kNoValue) {
  const int64_t bh = a.batch * a.heads, d = a.head_dim();
  const ValueId qr = m.node("Reshape", {q, m.dims(p + "/Constant_q", {a.seq_q, bh, d})}, p + "/Reshape_output_0");
  const ValueId qt = m.node("Transpose", {qr}, p + "/Transpose_output_0", {{"perm", std::vector<int64_t>{1, 0, 2}}});
  const ValueId kr = m.node("Reshape", {k, m.dims(p + "/Constant_k", {a.seq_k, bh, d})}, p + "/Reshape_1_output_0");
  const ValueId vr = m.node("Reshape", {v, m.dims(p + "/Constant_v", {a.seq_k, bh, d})}, p + "/Reshape_2_output_0");
  const ValueId vt = m.node("Transpose", {vr}, p + "/Transpose_1_output_0", {{"perm", std::vector<int64_t>{1, 0, 2}}});
  const ValueId qs = m.node("Div", {qt, m.scalar(p + "/Constant_scale", std::sqrt(static_cast<float>(d)))}, p + "/Div_output_0");
  const ValueId kt = m.node("Transpose", {kr}, p + "/Transpose_2_output_0", {{"perm", std::vector<int64_t>{1, 2, 0}}});
  ValueId scores = m.node("MatMul", {qs, kt}, p + "/MatMul_3_output_0");
  if (mask != graph::kNoValue) {
    const ValueId unsqueezed = m.node("Unsqueeze", {mask, m.dims(p + "/Constant_unsq", {0})}, p + "/Unsqueeze_output_0");
    const ValueId scaled = m.node("Mul", {scores, m.scalar(p + "/Constant_beta", 1.0f)}, p + "/Mul_3_output_0");
    const ValueId masked = m.node("Mul", {unsqueezed, m.scalar(p + "/Constant_alpha", 1.0f)}, p + "/Mul_4_output_0");
    scores = m.node("Add", {scaled, masked}, p + "/Add_2_output_0");
  }
  const ValueId probs = m.node("Softmax", {scores}, p + "/Softmax_output_0", {{"axis", int64_t{-1}}});
  const ValueId context = m.node("MatMul", {probs, vt}, p + "/MatMul_4_output_0");
  return m.node("Transpose", {context}, p + "/Transpose_3_output_0", {{"perm", std::vector<int64_t>{1, 0, 2}}});
}

// nn.MultiheadAttention(E, H)(query, key, value, need_weights=False) with separate
// projections (as exported when query, key and value are distinct tensors): returns [L, N, E].
inline ValueId exported_mha(GraphMaker& m, ValueId query, ValueId key, ValueId value, const AttentionDims& a,
                            const std::string& p, uint32_t seed, ValueId mask = graph::kNoValue) {
  const ValueId q = exported_linear(m, query, a.embed, a.embed, p + "/q", seed);
  const ValueId k = exported_linear(m, key, a.embed, a.embed, p + "/k", seed + 10);
  const ValueId v = exported_linear(m, value, a.embed, a.embed, p + "/v", seed + 20);
  const ValueId merged = exported_attention_core(m, q, k, v, a, p, mask);
  const ValueId rows = m.node("Reshape", {merged, m.dims(p + "/Constant_rows", {a.seq_q * a.batch, a.embed})},
                              p + "/Reshape_3_output_0");
  const ValueId gemm = m.node("Gemm",
                              {rows, m.random_constant(p + ".out_proj.weight", {a.embed, a.embed}, seed + 30, -0.5f, 0.5f),
                               m.random_constant(p + ".out_proj.bias", {a.embed}, seed + 31)},
                              p + "/Gemm_output_0", {{"transB", int64_t{1}}});
  return m.node("Reshape", {gemm, m.dims(p + "/Constant_out", {a.seq_q, a.batch, a.embed})}, p + "/Reshape_4_output_0");
}

}  // namespace omni::testing
