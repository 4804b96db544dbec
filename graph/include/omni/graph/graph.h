// The one IR: values (name, dtype, static shape, optional constant data) and nodes (op
// type, inputs, outputs, typed attributes). It serves the converter, the passes, the
// model-file writer/loader and the runtime planner alike.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "omni/dtype.h"
#include "omni/graph/attribute.h"
#include "omni/graph/metadata.h"
#include "omni/graph/shape.h"
#include "omni/graph/tensor_data.h"

namespace omni::graph {

using ValueId = int32_t;
// An omitted optional input (ONNX's empty input name).
inline constexpr ValueId kNoValue = -1;

struct Value {
  std::string name;
  DType dtype = DType::kFloat32;
  Shape shape;
  std::optional<TensorData> constant;  // set for initializers/weights

  bool is_constant() const { return constant.has_value(); }
};

struct Node {
  std::string op;    // op type, e.g. "Conv"
  std::string name;  // unique-ish, for messages
  std::vector<ValueId> inputs;
  std::vector<ValueId> outputs;
  Attributes attrs;
  // The arithmetic the converter chose for a layer (omni-convert --precision): kFloat32, or
  // kBFloat16 for operands rounded to bfloat16 and sums in float32, or kInt8 for quantized
  // operands and int32 sums (kernels/quantize.h; a Gemm's input_scale). A session runs it so
  // unless SessionOptions::precision overrides; a node without a kernel of that precision
  // runs in float32.
  DType precision = DType::kFloat32;

  bool has_input(size_t i) const { return i < inputs.size() && inputs[i] != kNoValue; }
  const AttrValue* find_attr(std::string_view key) const;
  // Typed getters: the attribute, or `fallback` when absent; omni::Error on a type mismatch.
  int64_t attr_int(std::string_view key, int64_t fallback) const;
  float attr_float(std::string_view key, float fallback) const;
  std::string attr_string(std::string_view key, std::string_view fallback) const;
  std::vector<int64_t> attr_ints(std::string_view key, std::vector<int64_t> fallback = {}) const;
  std::vector<float> attr_floats(std::string_view key, std::vector<float> fallback = {}) const;
  // "Conv 'conv1'": how messages name a node.
  std::string label() const;
};

class Graph {
 public:
  std::vector<Value> values;
  std::vector<Node> nodes;
  std::vector<ValueId> inputs;   // graph inputs, fed by the caller
  std::vector<ValueId> outputs;  // graph outputs, read by the caller
  Metadata metadata;

  ValueId add_value(std::string name, DType dtype, Shape shape);
  ValueId add_constant(std::string name, DType dtype, Shape shape, TensorData data);
  template <typename T>
  ValueId add_constant(std::string name, Shape shape, std::span<const T> values) {
    return add_constant(std::move(name), dtype_of<T>(), std::move(shape), TensorData::copy_of(values));
  }
  ValueId add_input(std::string name, DType dtype, Shape shape);
  Node& add_node(std::string op, std::vector<ValueId> inputs, std::vector<ValueId> outputs,
                 Attributes attrs = {}, std::string name = {});
  // The value with this name, or kNoValue.
  ValueId find_value(std::string_view name) const;

  const Value& value(ValueId id) const { return values.at(static_cast<size_t>(id)); }
  Value& value(ValueId id) { return values.at(static_cast<size_t>(id)); }
};

// Checks the graph's structure: ids in range, every value defined exactly once (graph input,
// constant or one node's output), node inputs defined, no cycle, known ops with the arity and
// attribute types of their schemas. Throws omni::Error naming the first problem.
void validate(const Graph& graph);

// Node indices in an order where every node comes after the producers of its inputs; ties
// keep the stored order. Throws omni::Error if the graph has a cycle.
std::vector<size_t> topological_order(const Graph& graph);

enum class ExistingShapes {
  kOverwrite,  // store the inferred dtype/shape (a freshly built or converted graph)
  kMustMatch,  // the stored ones must equal the inferred ones (an untrusted model file)
};

// Validates the graph, then runs every node's shape inference in topological order and
// stores (or checks, see ExistingShapes) each node output's dtype and shape.
void infer_shapes(Graph& graph, ExistingShapes existing = ExistingShapes::kOverwrite);

}  // namespace omni::graph
