// The graph under construction: ONNX names -> value ids, fresh names for the values the
// converter itself adds (which must never collide with a name the ONNX file uses later),
// and on-demand shape inference of what has been built so far (some op upgrades need the
// shapes of their inputs).
#pragma once

#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "omni/graph/graph.h"
#include "omni/onnx_import/convert.h"

namespace omni::onnx_import {

class GraphBuilder {
 public:
  // `reserved`: every value name the ONNX graph defines, so fresh names avoid them;
  // `consumed`: every name a node reads or the graph outputs (what some rewrites may drop).
  GraphBuilder(std::unordered_set<std::string> reserved, std::unordered_set<std::string> consumed)
      : reserved_(std::move(reserved)), consumed_(std::move(consumed)) {}

  // Values with ONNX names; a name defined twice is an error naming `where`.
  graph::ValueId define_constant(const std::string& name, Tensor tensor, const std::string& where);
  graph::ValueId define_input(const std::string& name, DType dtype, graph::Shape shape);
  graph::ValueId define_value(const std::string& name, const std::string& where);
  // The value with this ONNX (or fresh) name, or graph::kNoValue.
  graph::ValueId find(const std::string& name) const;

  // Values the converter adds, named `base` or `base_N` when that is taken.
  graph::ValueId add_int64_constant(const std::string& base, const std::vector<int64_t>& values);
  graph::ValueId add_float_scalar(const std::string& base, float value);
  graph::ValueId add_intermediate(const std::string& base);

  void add_node(graph::Node node) { graph_.nodes.push_back(std::move(node)); }
  // Whether a node of the ONNX graph reads this value, or the graph outputs it.
  bool consumed(graph::ValueId id) const { return consumed_.count(graph_.value(id).name) > 0; }
  // The value with the dtype and shape inferred from the graph built so far.
  const graph::Value& inferred(graph::ValueId id);

  graph::Graph& graph() { return graph_; }

 private:
  std::string fresh_name(const std::string& base) const;
  graph::ValueId remember(const std::string& name, graph::ValueId id, const std::string& where);

  graph::Graph graph_;
  std::unordered_map<std::string, graph::ValueId> by_name_;
  std::unordered_set<std::string> reserved_, consumed_;
  size_t inferred_nodes_ = 0;  // graph_.nodes.size() at the last inference
};

}  // namespace omni::onnx_import
