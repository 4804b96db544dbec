// An op's contract: arity, attributes (type, default) and shape inference. Each op (or a
// family of ops sharing one rule) is one small file in graph/ops/ that ends with
// OMNI_REGISTER_OP; validation, shape inference, the converter and the kernels all read it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omni/graph/graph.h"

namespace omni::graph {

struct AttrSpec {
  std::string name;
  AttrType type;
  std::optional<AttrValue> default_value;  // unset: optional without default, or required
  bool required = false;
};

// What shape inference sees of one node: its inputs' dtypes, shapes and (for constants)
// data, and where it writes its outputs' dtypes and shapes.
class InferContext {
 public:
  InferContext(const Graph& graph, const Node& node);

  const Node& node() const { return node_; }
  size_t num_inputs() const { return node_.inputs.size(); }
  size_t num_outputs() const { return node_.outputs.size(); }
  bool has_input(size_t i) const { return node_.has_input(i); }
  const Value& input(size_t i) const;
  const Shape& input_shape(size_t i) const { return input(i).shape; }
  DType input_dtype(size_t i) const { return input(i).dtype; }
  // The values of a constant integer (int64/int32) input, e.g. Reshape's shape; throws
  // omni::Error if the input is not a constant (our shapes are static).
  std::vector<int64_t> constant_ints(size_t i) const;
  // Same for a float input (e.g. Clip's min/max).
  float constant_float_scalar(size_t i) const;

  void set_output(size_t i, DType dtype, Shape shape);
  const std::vector<std::pair<DType, Shape>>& outputs() const { return outputs_; }

  // Throws omni::Error "<node label>: <message>" unless `condition` holds.
  void require(bool condition, const std::string& message) const;
  // Requires input i to have one of the dtypes.
  void require_dtype(size_t i, std::initializer_list<DType> allowed) const;

 private:
  const Graph& graph_;
  const Node& node_;
  std::vector<std::pair<DType, Shape>> outputs_;
};

using InferFn = void (*)(InferContext&);

struct OpSchema {
  std::string op;
  int min_inputs = 1;
  int max_inputs = 1;
  int min_outputs = 1;
  int max_outputs = 1;
  std::vector<AttrSpec> attrs;
  InferFn infer = nullptr;
};

// All registered schemas, keyed by op type.
class OpRegistry {
 public:
  static OpRegistry& global();
  void add(OpSchema schema);
  const OpSchema* find(std::string_view op) const;
  std::vector<std::string> op_names() const;

 private:
  std::vector<OpSchema> schemas_;
};

namespace detail {
struct OpRegistrar {
  explicit OpRegistrar(OpSchema schema) { OpRegistry::global().add(std::move(schema)); }
};
}  // namespace detail

// Registers a schema at static-initialization time: OMNI_REGISTER_OP(relu, {...});
#define OMNI_REGISTER_OP(id, ...) \
  static const ::omni::graph::detail::OpRegistrar omni_op_registrar_##id(::omni::graph::OpSchema __VA_ARGS__)

// Shape helpers shared by several ops' inference.
// Output = input 0's dtype and shape (unary elementwise ops).
void infer_same_as_input0(InferContext& ctx);
// Numpy broadcast of all inputs; output dtype = input 0's (binary/variadic elementwise).
void infer_broadcast(InferContext& ctx);

}  // namespace omni::graph
