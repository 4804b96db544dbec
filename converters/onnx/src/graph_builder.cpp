#include "graph_builder.h"

#include <span>

namespace omni::onnx_import {

graph::ValueId GraphBuilder::remember(const std::string& name, graph::ValueId id, const std::string& where) {
  check(!name.empty(), where + ": a value has an empty name");
  const auto [it, inserted] = by_name_.emplace(name, id);
  check(inserted, where + ": value '" + name + "' is defined more than once");
  return id;
}

graph::ValueId GraphBuilder::define_constant(const std::string& name, Tensor tensor, const std::string& where) {
  check(!by_name_.count(name), where + ": value '" + name + "' is defined more than once");
  const graph::ValueId id = graph_.add_constant(name, tensor.dtype, std::move(tensor.shape), std::move(tensor.data));
  return remember(name, id, where);
}

graph::ValueId GraphBuilder::define_input(const std::string& name, DType dtype, graph::Shape shape) {
  check(!by_name_.count(name), "graph input '" + name + "' is defined more than once");
  return remember(name, graph_.add_input(name, dtype, std::move(shape)), "graph input");
}

graph::ValueId GraphBuilder::define_value(const std::string& name, const std::string& where) {
  check(!by_name_.count(name), where + ": value '" + name + "' is defined more than once");
  return remember(name, graph_.add_value(name, DType::kFloat32, {}), where);
}

graph::ValueId GraphBuilder::find(const std::string& name) const {
  auto it = by_name_.find(name);
  return it == by_name_.end() ? graph::kNoValue : it->second;
}

std::string GraphBuilder::fresh_name(const std::string& base) const {
  auto taken = [&](const std::string& n) { return by_name_.count(n) || reserved_.count(n); };
  if (!taken(base)) return base;
  for (size_t k = 1;; ++k) {
    std::string candidate = base + "_" + std::to_string(k);
    if (!taken(candidate)) return candidate;
  }
}

graph::ValueId GraphBuilder::add_int64_constant(const std::string& base, const std::vector<int64_t>& values) {
  const std::string name = fresh_name(base);
  const graph::ValueId id = graph_.add_constant<int64_t>(name, {static_cast<int64_t>(values.size())},
                                                         std::span<const int64_t>(values));
  return remember(name, id, "converter");
}

graph::ValueId GraphBuilder::add_float_scalar(const std::string& base, float value) {
  const std::string name = fresh_name(base);
  return remember(name, graph_.add_constant<float>(name, {}, std::span<const float>(&value, 1)), "converter");
}

graph::ValueId GraphBuilder::add_intermediate(const std::string& base) {
  const std::string name = fresh_name(base);
  return remember(name, graph_.add_value(name, DType::kFloat32, {}), "converter");
}

const graph::Value& GraphBuilder::inferred(graph::ValueId id) {
  // Re-infer only when nodes were added since the last time (upgrades needing shapes are rare).
  if (inferred_nodes_ != graph_.nodes.size()) {
    graph::infer_shapes(graph_);
    inferred_nodes_ = graph_.nodes.size();
  }
  return graph_.value(id);
}

}  // namespace omni::onnx_import
