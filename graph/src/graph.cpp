#include "omni/graph/graph.h"

#include "omni/error.h"

namespace omni::graph {

const AttrValue* Node::find_attr(std::string_view key) const {
  auto it = attrs.find(key);
  return it == attrs.end() ? nullptr : &it->second;
}

namespace {
template <typename T>
T get_attr(const Node& node, std::string_view key, T fallback, AttrType expected) {
  const AttrValue* v = node.find_attr(key);
  if (!v) return fallback;
  if (const T* typed = std::get_if<T>(v)) return *typed;
  throw Error(node.label() + ": attribute '" + std::string(key) + "' must be of type " +
              std::string(attr_type_name(expected)) + ", not " + std::string(attr_type_name(type_of(*v))));
}
}  // namespace

int64_t Node::attr_int(std::string_view key, int64_t fallback) const {
  return get_attr<int64_t>(*this, key, fallback, AttrType::kInt);
}
float Node::attr_float(std::string_view key, float fallback) const {
  return get_attr<float>(*this, key, fallback, AttrType::kFloat);
}
std::string Node::attr_string(std::string_view key, std::string_view fallback) const {
  return get_attr<std::string>(*this, key, std::string(fallback), AttrType::kString);
}
std::vector<int64_t> Node::attr_ints(std::string_view key, std::vector<int64_t> fallback) const {
  return get_attr<std::vector<int64_t>>(*this, key, std::move(fallback), AttrType::kInts);
}
std::vector<float> Node::attr_floats(std::string_view key, std::vector<float> fallback) const {
  return get_attr<std::vector<float>>(*this, key, std::move(fallback), AttrType::kFloats);
}

std::string Node::label() const { return op + " '" + name + "'"; }

ValueId Graph::add_value(std::string name, DType dtype, Shape shape) {
  values.push_back(Value{std::move(name), dtype, std::move(shape), std::nullopt});
  return static_cast<ValueId>(values.size() - 1);
}

ValueId Graph::add_constant(std::string name, DType dtype, Shape shape, TensorData data) {
  check(data.size() == byte_size(shape, dtype),
        "constant '" + name + "': " + std::to_string(data.size()) + " bytes do not match " +
            std::string(dtype_name(dtype)) + to_string(shape));
  values.push_back(Value{std::move(name), dtype, std::move(shape), std::move(data)});
  return static_cast<ValueId>(values.size() - 1);
}

ValueId Graph::add_input(std::string name, DType dtype, Shape shape) {
  const ValueId id = add_value(std::move(name), dtype, std::move(shape));
  inputs.push_back(id);
  return id;
}

Node& Graph::add_node(std::string op, std::vector<ValueId> node_inputs, std::vector<ValueId> node_outputs,
                      Attributes attrs, std::string name) {
  if (name.empty()) name = op + "_" + std::to_string(nodes.size());
  nodes.push_back(Node{std::move(op), std::move(name), std::move(node_inputs), std::move(node_outputs), std::move(attrs)});
  return nodes.back();
}

ValueId Graph::find_value(std::string_view name) const {
  for (size_t i = 0; i < values.size(); ++i) {
    if (values[i].name == name) return static_cast<ValueId>(i);
  }
  return kNoValue;
}

}  // namespace omni::graph
