#include "exporter_patterns.h"
#include "pass_test_util.h"

namespace omni::testing {
namespace {

using graph::fuse_attention;

const graph::Node& only(const Graph& g, const std::string& op) {
  for (const graph::Node& n : g.nodes) {
    if (n.op == op) return n;
  }
  throw Error("no " + op);
}

TEST(FuseAttention, MultiheadAttentionSelfAttention) {
  GraphMaker m;
  const AttentionDims a;  // L = S = 5, N = 2, E = 8, H = 2
  const ValueId q = m.input("query", {5, 2, 8}), k = m.input("key", {5, 2, 8}), v = m.input("value", {5, 2, 8});
  m.output(exported_mha(m, q, k, v, a, "/m", 1));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_attention(g), 1);
  EXPECT_EQ(count_ops(g, "Softmax"), 0);
  EXPECT_EQ(count_ops(g, "Transpose"), 0);
  const graph::Node& att = only(g, "Attention");
  EXPECT_EQ(att.attr_int("num_heads", 0), 2);
  EXPECT_FLOAT_EQ(att.attr_float("scale", 0), 0.5f);  // 1 / sqrt(4)
  EXPECT_EQ(att.inputs[0], g.find_value("/m/q/Add_output_0"));
  EXPECT_EQ(att.inputs[2], g.find_value("/m/v/Add_output_0"));
  EXPECT_EQ(g.value(att.outputs[0]).shape, (Shape{5, 2, 8}));
  // Projections, the Reshape back to the heads layout, out_proj.
  EXPECT_EQ(op_list(g), "MatMul Add MatMul Add MatMul Add Attention Reshape Reshape Gemm Reshape");
  EXPECT_TRUE(same_results(before, g));
}

TEST(FuseAttention, CrossAttentionMoreHeads) {
  GraphMaker m;
  AttentionDims a;
  a.seq_q = 3;
  a.seq_k = 7;
  a.batch = 1;
  a.embed = 12;
  a.heads = 3;
  const ValueId q = m.input("tgt", {3, 1, 12}), memory = m.input("memory", {7, 1, 12});
  m.output(exported_mha(m, q, memory, memory, a, "/cross", 2));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_attention(g), 1);
  EXPECT_EQ(only(g, "Attention").attr_int("num_heads", 0), 3);
  EXPECT_TRUE(same_results(before, g));
}

// attn_mask as exported: Unsqueeze(mask) and baddbmm's `scores * 1.0 + mask * 1.0`.
TEST(FuseAttention, WithMaskAsExported) {
  GraphMaker m;
  const AttentionDims a;
  const ValueId x = m.input("x", {5, 2, 8});
  const ValueId mask = m.input("attn_mask", {5, 5});
  m.output(exported_mha(m, x, x, x, a, "/m", 3, mask));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_attention(g), 1);
  const graph::Node& att = only(g, "Attention");
  ASSERT_EQ(att.inputs.size(), 4u);
  EXPECT_EQ(att.inputs[3], g.find_value("/m/Mul_4_output_0"));  // mask * 1.0 stays (remove_identity takes it)
  EXPECT_FLOAT_EQ(att.attr_float("scale", 0), 0.5f);            // 1/2 on q times 1.0 on the scores
  EXPECT_TRUE(same_results(before, g));
}

// Attention written by hand: scale on the scores (Mul), mask added first, per-head mask.
TEST(FuseAttention, ScaleOnScoresAndPerHeadMask) {
  GraphMaker m;
  const ValueId q = m.input("q", {4, 1, 6}), k = m.input("k", {4, 1, 6}), v = m.input("v", {4, 1, 9});
  const auto split = [&](ValueId t, int64_t d, const std::string& p, std::vector<int64_t> perm) {
    const ValueId r = m.node("Reshape", {t, m.dims(p + "_s", {4, 3, d})}, p + "_r");
    return m.node("Transpose", {r}, p + "_t", {{"perm", perm}});
  };
  const ValueId qt = split(q, 2, "q", {1, 0, 2}), kt = split(k, 2, "k", {1, 2, 0}), vt = split(v, 3, "v", {1, 0, 2});
  const ValueId s = m.node("Mul", {m.scalar("scale", 0.3f), m.node("MatMul", {qt, kt}, "qk")}, "scaled");
  const ValueId masked = m.node("Add", {m.input("head_mask", {3, 4, 4}), s}, "masked");
  const ValueId p = m.node("Softmax", {masked}, "p", {{"axis", int64_t{2}}});
  m.output(m.node("Transpose", {m.node("MatMul", {p, vt}, "ctx")}, "y", {{"perm", std::vector<int64_t>{1, 0, 2}}}));
  const Graph before = m.build();
  Graph g = before;
  EXPECT_EQ(fuse_attention(g), 1);
  ASSERT_EQ(op_list(g), "Attention Reshape");
  EXPECT_FLOAT_EQ(g.nodes[0].attr_float("scale", 0), 0.3f);
  EXPECT_EQ(g.value(g.outputs[0]).name, "y");
  EXPECT_EQ(g.value(g.outputs[0]).shape, (Shape{4, 3, 3}));
  EXPECT_TRUE(same_results(before, g));
}

// The MHA core with one thing changed; `change` picks which.
Graph near_miss(int change) {
  GraphMaker m;
  const ValueId q = m.input("q", {4, 2, 8}), k = m.input("k", {4, 2, 8}), v = m.input("v", {4, 2, 8});
  const auto split = [&](ValueId t, const std::string& p, std::vector<int64_t> perm) {
    const ValueId r = m.node("Reshape", {t, m.dims(p + "_s", {4, 4, 4})}, p + "_r");
    return m.node("Transpose", {r}, p + "_t", {{"perm", perm}});
  };
  const ValueId qt = split(q, "q", {1, 0, 2});
  // change 0: K not transposed to [B, d, S] but [B, S, d] (shapes still fit: S = d = 4).
  const ValueId kt = split(k, "k", change == 0 ? std::vector<int64_t>{1, 0, 2} : std::vector<int64_t>{1, 2, 0});
  const ValueId vt = split(v, "v", {1, 0, 2});
  // change 1: a per-element (not scalar) scale.
  const ValueId scale = change == 1 ? m.random_constant("scale", {4, 4, 4}, 1) : m.scalar("scale", 0.5f);
  const ValueId qs = m.node("Mul", {qt, scale}, "qs");
  const ValueId scores = m.node("MatMul", {qs, kt}, "scores");
  // change 2: softmax over the queries.
  const ValueId p = m.node("Softmax", {scores}, "p", {{"axis", int64_t{change == 2 ? 1 : -1}}});
  const ValueId ctx = m.node("MatMul", {p, vt}, "ctx");
  // change 3: merged back with another permutation.
  m.output(m.node("Transpose", {ctx}, "y", {{"perm", change == 3 ? std::vector<int64_t>{2, 1, 0} : std::vector<int64_t>{1, 0, 2}}}));
  if (change == 4) m.output(p);                                   // the weights are returned (need_weights)
  if (change == 5) m.output(m.node("Relu", {scores}, "scores_reader"));
  if (change == 6) m.output(m.node("Relu", {qt}, "q_reader"));     // the head split is read elsewhere
  return m.build();
}

TEST(FuseAttention, NearMissesStay) {
  for (int change = 0; change < 7; ++change) {
    Graph g = near_miss(change);
    const std::string ops = op_list(g);
    EXPECT_EQ(fuse_attention(g), 0) << "change " << change;
    EXPECT_EQ(op_list(g), ops) << "change " << change;
  }
  Graph unchanged = near_miss(-1);
  EXPECT_EQ(fuse_attention(unchanged), 1);  // while the unchanged one fuses
}

}  // namespace
}  // namespace omni::testing
