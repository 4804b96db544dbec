#include "omni/graph/op_schema.h"

#include <algorithm>
#include <cstring>

#include "omni/error.h"

namespace omni::graph {

OpRegistry& OpRegistry::global() {
  static OpRegistry registry;
  return registry;
}

void OpRegistry::add(OpSchema schema) {
  if (find(schema.op)) throw Error("op schema '" + schema.op + "' is registered twice");
  schemas_.push_back(std::move(schema));
}

const OpSchema* OpRegistry::find(std::string_view op) const {
  auto it = std::find_if(schemas_.begin(), schemas_.end(), [&](const OpSchema& s) { return s.op == op; });
  return it == schemas_.end() ? nullptr : &*it;
}

std::vector<std::string> OpRegistry::op_names() const {
  std::vector<std::string> names;
  for (const OpSchema& s : schemas_) names.push_back(s.op);
  std::sort(names.begin(), names.end());
  return names;
}

InferContext::InferContext(const Graph& graph, const Node& node)
    : graph_(graph), node_(node), outputs_(node.outputs.size()) {}

const Value& InferContext::input(size_t i) const {
  require(has_input(i), "input " + std::to_string(i) + " is missing");
  return graph_.value(node_.inputs[i]);
}

std::vector<int64_t> InferContext::constant_ints(size_t i) const {
  const Value& v = input(i);
  require(v.is_constant(), "input " + std::to_string(i) + " ('" + v.name +
                               "') must be a constant: shapes are static, fold it in the converter");
  const int64_t n = numel(v.shape);
  std::vector<int64_t> out(static_cast<size_t>(n));
  if (v.dtype == DType::kInt64) {
    if (n) std::memcpy(out.data(), v.constant->data(), out.size() * sizeof(int64_t));
  } else if (v.dtype == DType::kInt32) {
    for (int64_t k = 0; k < n; ++k) out[k] = v.constant->as<int32_t>()[k];
  } else {
    require(false, "input " + std::to_string(i) + " must be int64 or int32");
  }
  return out;
}

float InferContext::constant_float_scalar(size_t i) const {
  const Value& v = input(i);
  require(v.is_constant() && v.dtype == DType::kFloat32 && numel(v.shape) == 1,
          "input " + std::to_string(i) + " must be a constant float32 scalar");
  return v.constant->as<float>()[0];
}

void InferContext::set_output(size_t i, DType dtype, Shape shape) {
  require(i < outputs_.size(), "has no output " + std::to_string(i));
  numel(shape);  // rejects negative or oversized shapes
  outputs_[i] = {dtype, std::move(shape)};
}

void InferContext::require(bool condition, const std::string& message) const {
  if (!condition) throw Error(node_.label() + ": " + message);
}

void InferContext::require_dtype(size_t i, std::initializer_list<DType> allowed) const {
  const DType t = input_dtype(i);
  if (std::find(allowed.begin(), allowed.end(), t) != allowed.end()) return;
  std::string names;
  for (DType a : allowed) names += (names.empty() ? "" : ", ") + std::string(dtype_name(a));
  require(false, "input " + std::to_string(i) + " has dtype " + std::string(dtype_name(t)) + ", expected one of " + names);
}

void infer_same_as_input0(InferContext& ctx) {
  for (size_t i = 0; i < ctx.num_outputs(); ++i) ctx.set_output(i, ctx.input_dtype(0), ctx.input_shape(0));
}

void infer_broadcast(InferContext& ctx) {
  Shape shape = ctx.input_shape(0);
  for (size_t i = 1; i < ctx.num_inputs(); ++i) {
    ctx.require(ctx.input_dtype(i) == ctx.input_dtype(0), "inputs must share one dtype");
    try {
      shape = broadcast_shapes(shape, ctx.input_shape(i));
    } catch (const Error& e) {
      ctx.require(false, e.what());
    }
  }
  ctx.set_output(0, ctx.input_dtype(0), shape);
}

}  // namespace omni::graph
