#include "pass_util.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <unordered_set>

#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph::passes {

GraphIndex::GraphIndex(const Graph& graph)
    : producer_(graph.values.size(), kNoNode), uses_(graph.values.size()), graph_output_(graph.values.size(), false) {
  for (size_t n = 0; n < graph.nodes.size(); ++n) {
    const Node& node = graph.nodes[n];
    for (ValueId id : node.outputs) producer_[static_cast<size_t>(id)] = static_cast<int64_t>(n);
    for (size_t slot = 0; slot < node.inputs.size(); ++slot) {
      if (node.inputs[slot] != kNoValue) uses_[static_cast<size_t>(node.inputs[slot])].push_back({n, slot});
    }
  }
  for (ValueId id : graph.outputs) graph_output_[static_cast<size_t>(id)] = true;
  graph_ = &graph;
}

int64_t GraphIndex::sole_consumer(ValueId id) const {
  if (!used_exactly(id, 1)) return kNoNode;
  return static_cast<int64_t>(uses(id)[0].node);
}

int64_t GraphIndex::sole_producer(ValueId id, std::string_view op) const {
  const int64_t p = producer(id);
  if (p == kNoNode || graph_->nodes[static_cast<size_t>(p)].op != op || !used_exactly(id, 1)) return kNoNode;
  return p;
}

std::optional<float> constant_scalar(const Graph& graph, ValueId id) {
  if (id == kNoValue) return std::nullopt;
  const Value& v = graph.value(id);
  if (!v.is_constant() || v.dtype != DType::kFloat32 || numel(v.shape) != 1) return std::nullopt;
  return v.constant->as<float>()[0];
}

bool constant_all_equal(const Graph& graph, ValueId id, double value) {
  if (id == kNoValue) return false;
  const Value& v = graph.value(id);
  if (!v.is_constant()) return false;
  const int64_t n = numel(v.shape);
  auto all = [&](auto* data) {
    for (int64_t i = 0; i < n; ++i) {
      if (static_cast<double>(data[i]) != value) return false;
    }
    return true;
  };
  switch (v.dtype) {
    case DType::kFloat32: return all(v.constant->as<float>());
    case DType::kInt64: return all(v.constant->as<int64_t>());
    case DType::kInt32: return all(v.constant->as<int32_t>());
    default: return false;
  }
}

bool nearly_equal(double a, double b) { return std::fabs(a - b) <= 1e-6 * std::max(std::fabs(a), std::fabs(b)); }

ValueId other_input(const Node& node, ValueId one) {
  if (node.inputs.size() != 2 || node.inputs[0] == node.inputs[1]) return kNoValue;
  if (node.inputs[0] == one) return node.inputs[1];
  if (node.inputs[1] == one) return node.inputs[0];
  return kNoValue;
}

bool infers_to(const Graph& graph, const Node& node, const std::vector<Shape>& shapes) {
  const OpSchema* schema = OpRegistry::global().find(node.op);
  if (!schema || node.outputs.size() != shapes.size()) return false;
  InferContext ctx(graph, node);
  try {
    schema->infer(ctx);
  } catch (const Error&) {
    return false;
  }
  for (size_t i = 0; i < shapes.size(); ++i) {
    if (ctx.outputs()[i].second != shapes[i]) return false;
  }
  return true;
}

std::string fresh_name(const Graph& graph, const std::string& base) {
  std::unordered_set<std::string_view> taken;
  for (const Value& v : graph.values) taken.insert(v.name);
  if (!taken.count(base)) return base;
  for (size_t k = 1;; ++k) {
    std::string candidate = base + "_" + std::to_string(k);
    if (!taken.count(candidate)) return candidate;
  }
}

ValueId add_shape_constant(Graph& graph, const std::string& base, const std::vector<int64_t>& dims) {
  return graph.add_constant<int64_t>(fresh_name(graph, base), {static_cast<int64_t>(dims.size())},
                                     std::span<const int64_t>(dims));
}

void replace_nodes(Graph& graph, std::vector<size_t> remove, std::vector<Node> replacements) {
  std::sort(remove.begin(), remove.end());
  remove.erase(std::unique(remove.begin(), remove.end()), remove.end());
  std::vector<Node> nodes;
  nodes.reserve(graph.nodes.size() - remove.size() + replacements.size());
  size_t next = 0;  // into `remove`
  for (size_t n = 0; n < graph.nodes.size(); ++n) {
    if (next < remove.size() && remove[next] == n) {
      if (++next == remove.size()) {
        for (Node& r : replacements) nodes.push_back(std::move(r));
      }
      continue;
    }
    nodes.push_back(std::move(graph.nodes[n]));
  }
  graph.nodes = std::move(nodes);
}

void replace_uses(Graph& graph, ValueId from, ValueId to) {
  for (Node& node : graph.nodes) {
    std::replace(node.inputs.begin(), node.inputs.end(), from, to);
  }
}

bool bypass_node(Graph& graph, const GraphIndex& index, size_t node, ValueId through) {
  const ValueId out = graph.nodes[node].outputs[0];
  if (!index.is_graph_output(out)) {
    replace_uses(graph, out, through);
  } else if (graph.value(through).is_constant()) {
    graph.value(out).constant = graph.value(through).constant;  // shares the bytes
  } else {
    const int64_t producer = index.producer(through);
    if (producer == kNoNode || index.is_graph_output(through)) return false;
    // The producer writes the graph output under its own name; other readers follow.
    for (ValueId& id : graph.nodes[static_cast<size_t>(producer)].outputs) {
      if (id == through) id = out;
    }
    replace_uses(graph, through, out);
  }
  graph.nodes.erase(graph.nodes.begin() + static_cast<std::ptrdiff_t>(node));
  return true;
}

int drop_unused_values(Graph& graph) {
  std::vector<bool> used(graph.values.size(), false);
  auto mark = [&](ValueId id) {
    if (id != kNoValue) used[static_cast<size_t>(id)] = true;
  };
  for (ValueId id : graph.inputs) mark(id);
  for (ValueId id : graph.outputs) mark(id);
  for (const Node& node : graph.nodes) {
    for (ValueId id : node.inputs) mark(id);
    for (ValueId id : node.outputs) mark(id);
  }
  std::vector<ValueId> renumbered(graph.values.size(), kNoValue);
  std::vector<Value> kept;
  int dropped_constants = 0;
  for (size_t i = 0; i < graph.values.size(); ++i) {
    if (used[i]) {
      renumbered[i] = static_cast<ValueId>(kept.size());
      kept.push_back(std::move(graph.values[i]));
    } else if (graph.values[i].is_constant()) {
      ++dropped_constants;
    }
  }
  if (kept.size() == graph.values.size()) {
    graph.values = std::move(kept);
    return 0;
  }
  auto renumber = [&](ValueId& id) {
    if (id != kNoValue) id = renumbered[static_cast<size_t>(id)];
  };
  for (ValueId& id : graph.inputs) renumber(id);
  for (ValueId& id : graph.outputs) renumber(id);
  for (Node& node : graph.nodes) {
    for (ValueId& id : node.inputs) renumber(id);
    for (ValueId& id : node.outputs) renumber(id);
  }
  graph.values = std::move(kept);
  return dropped_constants;
}

int rewrite_until_stable(Graph& graph, Rule rule) {
  // Every rule removes at least one node or one value it matched, so a graph can take only
  // so many rewrites; the cap turns a rule bug into an error instead of a hang.
  const size_t cap = 4 * (graph.nodes.size() + graph.values.size()) + 64;
  int rewrites = 0;
  for (bool applied = true; applied;) {
    applied = false;
    const GraphIndex index(graph);
    for (size_t n = 0; n < graph.nodes.size() && !applied; ++n) applied = rule(graph, index, n);
    if (applied) {
      check(static_cast<size_t>(++rewrites) <= cap, "graph pass does not reach a fixed point (internal error)");
    }
  }
  drop_unused_values(graph);
  return rewrites;
}

}  // namespace omni::graph::passes
