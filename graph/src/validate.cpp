// Structural validation, topological ordering and shape inference over a whole graph.
#include <algorithm>
#include <queue>

#include "omni/error.h"
#include "omni/graph/graph.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {

namespace {

void check_value_id(const Graph& g, ValueId id, const std::string& where) {
  check(id >= 0 && static_cast<size_t>(id) < g.values.size(),
        where + ": value index " + std::to_string(id) + " is out of range (graph has " +
            std::to_string(g.values.size()) + " values)");
}

void check_attributes(const Node& node, const OpSchema& schema) {
  for (const auto& [key, value] : node.attrs) {
    // (A named copy of the binding: clang 14 cannot capture a structured binding.)
    const std::string& name = key;
    auto spec = std::find_if(schema.attrs.begin(), schema.attrs.end(), [&name](const AttrSpec& s) { return s.name == name; });
    check(spec != schema.attrs.end(), node.label() + ": unknown attribute '" + key + "'");
    check(type_of(value) == spec->type, node.label() + ": attribute '" + key + "' must be of type " +
                                            std::string(attr_type_name(spec->type)) + ", not " +
                                            std::string(attr_type_name(type_of(value))));
  }
  for (const AttrSpec& spec : schema.attrs) {
    check(!spec.required || node.attrs.count(spec.name), node.label() + ": required attribute '" + spec.name + "' is missing");
  }
}

}  // namespace

void validate(const Graph& g) {
  // Who defines each value: -2 nobody yet, -1 graph input or constant, else a node index.
  std::vector<int64_t> definer(g.values.size(), -2);
  auto define = [&](ValueId id, int64_t by, const std::string& where) {
    check_value_id(g, id, where);
    check(definer[id] == -2, where + ": value '" + g.values[id].name + "' is defined more than once");
    definer[id] = by;
  };
  for (size_t i = 0; i < g.values.size(); ++i) {
    if (g.values[i].is_constant()) {
      definer[i] = -1;
      const Value& v = g.values[i];
      check(v.constant->size() == byte_size(v.shape, v.dtype),
            "constant '" + v.name + "' holds " + std::to_string(v.constant->size()) + " bytes, its type " +
                std::string(dtype_name(v.dtype)) + to_string(v.shape) + " needs " +
                std::to_string(byte_size(v.shape, v.dtype)));
    }
  }
  for (ValueId id : g.inputs) {
    check_value_id(g, id, "graph input");
    check(!g.values[id].is_constant(), "graph input '" + g.values[id].name + "' must not be a constant");
    define(id, -1, "graph input");
  }
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    const Node& node = g.nodes[n];
    const OpSchema* schema = OpRegistry::global().find(node.op);
    check(schema != nullptr, "node '" + node.name + "': unsupported op type '" + node.op + "'");
    const int ni = static_cast<int>(node.inputs.size());
    const int no = static_cast<int>(node.outputs.size());
    check(ni >= schema->min_inputs && ni <= schema->max_inputs,
          node.label() + ": takes " + std::to_string(schema->min_inputs) + ".." + std::to_string(schema->max_inputs) +
              " inputs, got " + std::to_string(ni));
    check(no >= schema->min_outputs && no <= schema->max_outputs,
          node.label() + ": has " + std::to_string(schema->min_outputs) + ".." + std::to_string(schema->max_outputs) +
              " outputs, got " + std::to_string(no));
    for (ValueId id : node.inputs) {
      if (id != kNoValue) check_value_id(g, id, node.label());
    }
    for (ValueId id : node.outputs) define(id, static_cast<int64_t>(n), node.label());
    check_attributes(node, *schema);
  }
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    for (ValueId id : g.nodes[n].inputs) {
      if (id == kNoValue) continue;
      check(definer[id] != -2, g.nodes[n].label() + ": input '" + g.values[id].name + "' is never defined");
    }
  }
  for (ValueId id : g.outputs) {
    check_value_id(g, id, "graph output");
    check(definer[id] != -2, "graph output '" + g.values[id].name + "' is never defined");
  }
  topological_order(g);  // throws on a cycle
}

std::vector<size_t> topological_order(const Graph& g) {
  std::vector<int64_t> producer(g.values.size(), -1);
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    for (ValueId id : g.nodes[n].outputs) {
      if (id >= 0 && static_cast<size_t>(id) < producer.size()) producer[id] = static_cast<int64_t>(n);
    }
  }
  std::vector<size_t> pending(g.nodes.size(), 0);
  std::vector<std::vector<size_t>> consumers(g.nodes.size());
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    for (ValueId id : g.nodes[n].inputs) {
      if (id < 0 || static_cast<size_t>(id) >= producer.size() || producer[id] < 0) continue;
      ++pending[n];
      consumers[producer[id]].push_back(n);
    }
  }
  // A min-heap keeps the stored order among ready nodes, so an ordered graph stays as it is.
  std::priority_queue<size_t, std::vector<size_t>, std::greater<>> ready;
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    if (pending[n] == 0) ready.push(n);
  }
  std::vector<size_t> order;
  order.reserve(g.nodes.size());
  while (!ready.empty()) {
    const size_t n = ready.top();
    ready.pop();
    order.push_back(n);
    for (size_t c : consumers[n]) {
      if (--pending[c] == 0) ready.push(c);
    }
  }
  check(order.size() == g.nodes.size(), "the graph has a cycle");
  return order;
}

void infer_shapes(Graph& g, ExistingShapes existing) {
  validate(g);
  for (size_t n : topological_order(g)) {
    const Node& node = g.nodes[n];
    InferContext ctx(g, node);
    OpRegistry::global().find(node.op)->infer(ctx);
    for (size_t i = 0; i < node.outputs.size(); ++i) {
      Value& out = g.values[node.outputs[i]];
      const auto& [dtype, shape] = ctx.outputs()[i];
      if (existing == ExistingShapes::kMustMatch) {
        check(out.dtype == dtype && out.shape == shape,
              node.label() + ": output '" + out.name + "' is stored as " + std::string(dtype_name(out.dtype)) +
                  to_string(out.shape) + " but the op gives " + std::string(dtype_name(dtype)) + to_string(shape));
      } else {
        out.dtype = dtype;
        out.shape = shape;
      }
    }
  }
}

}  // namespace omni::graph
