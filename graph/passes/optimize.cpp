// The pass manager: the passes in a fixed order, repeated until a whole round rewrites nothing.
// Order: folding and clean-up first (so patterns see constants and no Identity/x*1 in between),
// then fusions from the most specific to the most general (Conv+Add+Relu before Add+Relu;
// attention, LayerNorm and GELU before MatMul+Add turns their inputs into Reshape/Gemm chains),
// reshape-chain collapsing, which cleans up what MatMul+Add and attention leave, and last the
// merging of equal constants the fusions may have made.
#include <algorithm>
#include <functional>

#include "omni/error.h"
#include "omni/graph/passes.h"

namespace omni::graph {
namespace {

struct Pass {
  const char* name;
  std::function<int(Graph&, const PassOptions&)> run;
};

const std::vector<Pass>& passes_in_order() {
  static const std::vector<Pass> passes = {
      {"fold_constants", [](Graph& g, const PassOptions& o) { return fold_constants(g, o); }},
      {"remove_identity", [](Graph& g, const PassOptions&) { return remove_identity(g); }},
      {"eliminate_dead_nodes", [](Graph& g, const PassOptions&) { return eliminate_dead_nodes(g); }},
      {"fuse_conv_batch_norm", [](Graph& g, const PassOptions&) { return fuse_conv_batch_norm(g); }},
      {"fuse_conv_activation", [](Graph& g, const PassOptions&) { return fuse_conv_activation(g); }},
      {"fuse_layer_norm", [](Graph& g, const PassOptions&) { return fuse_layer_norm(g); }},
      {"fuse_gelu", [](Graph& g, const PassOptions&) { return fuse_gelu(g); }},
      {"fuse_attention", [](Graph& g, const PassOptions&) { return fuse_attention(g); }},
      {"fuse_matmul_add", [](Graph& g, const PassOptions&) { return fuse_matmul_add(g); }},
      {"fuse_add_relu", [](Graph& g, const PassOptions&) { return fuse_add_relu(g); }},
      {"fuse_reshape_chain", [](Graph& g, const PassOptions&) { return fuse_reshape_chain(g); }},
      {"deduplicate_constants", [](Graph& g, const PassOptions&) { return deduplicate_constants(g); }},
  };
  return passes;
}

}  // namespace

std::vector<std::string> pass_names() {
  std::vector<std::string> names;
  for (const Pass& p : passes_in_order()) names.emplace_back(p.name);
  return names;
}

std::vector<PassResult> optimize(Graph& graph, const PassOptions& options) {
  for (const std::string& name : options.disabled) {
    const std::vector<std::string> known = pass_names();
    check(std::find(known.begin(), known.end(), name) != known.end(), "unknown graph pass '" + name + "'");
  }
  std::vector<PassResult> results;
  for (const Pass& p : passes_in_order()) results.push_back({p.name, 0});
  auto enabled = [&](const Pass& p) {
    return std::find(options.disabled.begin(), options.disabled.end(), p.name) == options.disabled.end();
  };
  // The fusions expect inferred shapes; folding infers them, or infer_shapes if it is off.
  if (!enabled(passes_in_order().front())) infer_shapes(graph);
  for (int round = 0; round < options.max_rounds; ++round) {
    int rewrites = 0;
    for (size_t i = 0; i < passes_in_order().size(); ++i) {
      const Pass& p = passes_in_order()[i];
      if (!enabled(p)) continue;
      const int r = p.run(graph, options);
      results[i].rewrites += r;
      rewrites += r;
    }
    if (rewrites == 0) break;
  }
  infer_shapes(graph);  // the graph leaves valid and shape-inferred
  return results;
}

}  // namespace omni::graph
