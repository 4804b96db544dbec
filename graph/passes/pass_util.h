// What the passes share: an index of who produces and who uses each value, the checks that
// patterns make of constants and uses, and the edits they make (replace nodes, bypass a
// pass-through node, drop what nothing uses). Internal to graph/passes/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph::passes {

inline constexpr int64_t kNoNode = -1;

// One use of a value: input `slot` of node `node`.
struct Use {
  size_t node;
  size_t slot;
};

// Producers and uses of every value, for one state of the graph (rebuild after an edit).
class GraphIndex {
 public:
  explicit GraphIndex(const Graph& graph);

  // The node that writes `id`, or kNoNode (graph input, constant, undefined).
  int64_t producer(ValueId id) const { return producer_[static_cast<size_t>(id)]; }
  const std::vector<Use>& uses(ValueId id) const { return uses_[static_cast<size_t>(id)]; }
  bool is_graph_output(ValueId id) const { return graph_output_[static_cast<size_t>(id)]; }
  // The node that is the one and only use of `id` (which is no graph output), or kNoNode.
  int64_t sole_consumer(ValueId id) const;
  // The producer of `id` if it is a node of type `op` and `id` is used exactly once (by the
  // pattern looking at it) and is no graph output; else kNoNode. How a pattern walks back
  // through its own intermediates.
  int64_t sole_producer(ValueId id, std::string_view op) const;
  // Whether `id` is an intermediate a pattern may absorb: used exactly `count` times (all by
  // the pattern, which the caller checks) and no graph output.
  bool used_exactly(ValueId id, size_t count) const {
    return !is_graph_output(id) && uses(id).size() == count;
  }

 private:
  std::vector<int64_t> producer_;
  std::vector<std::vector<Use>> uses_;
  std::vector<bool> graph_output_;
  const Graph* graph_ = nullptr;
};

// The value of a float32 constant with exactly one element (shape [] or [1, ...]), if `id` is one.
std::optional<float> constant_scalar(const Graph& graph, ValueId id);
// Whether `id` is a constant whose every element equals `value` (float32, int64 or int32).
bool constant_all_equal(const Graph& graph, ValueId id, double value);
// Whether `a` and `b` agree to a relative 1e-6 (exporters round constants to float).
bool nearly_equal(double a, double b);

// The input of a two-input node that is not `one` (for commutative ops); kNoValue if the
// node does not take `one` exactly once.
ValueId other_input(const Node& node, ValueId one);

// Whether `node` (not yet in the graph; its inputs are graph values) passes its schema's
// shape inference with outputs of these shapes: the last check of a fused node, so a fusion
// never writes a node its op would reject.
bool infers_to(const Graph& graph, const Node& node, const std::vector<Shape>& shapes);

// A value name not used in the graph yet: `base`, else base_1, base_2, ...
std::string fresh_name(const Graph& graph, const std::string& base);
// A new int64 1-D constant (e.g. a Reshape's shape).
ValueId add_shape_constant(Graph& graph, const std::string& base, const std::vector<int64_t>& dims);

// Replaces the nodes at `remove` (indices) by `replacements`, which take the place of the
// last removed node in storage order (the order only breaks topological ties).
void replace_nodes(Graph& graph, std::vector<size_t> remove, std::vector<Node> replacements);

// Makes every node input that reads `from` read `to` instead (graph outputs untouched).
void replace_uses(Graph& graph, ValueId from, ValueId to);

// Removes the single-input-to-output node `node`, whose output 0 equals its input `through`
// (Identity, Dropout, a no-op Reshape). Consumers of the output read `through` instead; if the
// output is a graph output, the producer of `through` is made to write it, or it becomes the
// constant `through` is, so the graph output keeps its name. Returns false and changes
// nothing when that cannot be done (`through` is a graph input or another graph output).
// The node's other outputs must be unused.
bool bypass_node(Graph& graph, const GraphIndex& index, size_t node, ValueId through);

// Drops values that no node reads or writes and that are no graph input or output (unused
// constants, outputs of removed nodes), renumbering the rest. Returns how many constants went.
int drop_unused_values(Graph& graph);

// A rule looks at node `node`; if its pattern is there, it edits the graph and returns true.
// The index is that of the graph as the rule sees it; after an edit it is rebuilt.
using Rule = bool (*)(Graph& graph, const GraphIndex& index, size_t node);
// Applies `rule` at every node until it applies nowhere; then drops unused values. Returns
// the number of rewrites.
int rewrite_until_stable(Graph& graph, Rule rule);

}  // namespace omni::graph::passes
