// ModelProto -> graph::Graph: opset and op checks first (every unsupported op reported in one
// error), then initializers, inputs, nodes (each upgraded to its opset-17 form, custom-domain
// ops mapped to ours), outputs, metadata (metadata.cpp), and finally shape inference, which
// validates the whole graph.
#include <climits>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <unordered_set>

#include "attributes.h"
#include "graph_builder.h"
#include "metadata.h"
#include "omni/graph/op_schema.h"
#include "omni/onnx_import/convert.h"

#include "omni/graph/passes.h"
#include "omni/node_evaluator.h"
#include "op_versions.h"

namespace omni::onnx_import {

namespace {

bool is_default_domain(const std::string& domain) { return domain.empty() || domain == "ai.onnx"; }

// ONNX node names are optional; ours are "<op>_<index>" then, as graph::Graph names them.
std::string node_name(const onnx::NodeProto& node, size_t index) {
  return node.name().empty() ? node.op_type() + "_" + std::to_string(index) : node.name();
}

// The default-domain opset the model imports; nullopt if it imports none.
std::optional<int64_t> default_opset(const onnx::ModelProto& model) {
  std::optional<int64_t> version;
  for (const onnx::OperatorSetIdProto& import : model.opset_import()) {
    if (!is_default_domain(import.domain())) continue;
    check(!version, "the model imports the default ONNX domain twice");
    version = import.version();
  }
  // IR versions 1 and 2 predate opset imports and mean opset 1.
  if (!version && model.ir_version() > 0 && model.ir_version() < 3) version = 1;
  if (!version) return std::nullopt;
  check(*version >= 1, "the model imports default-domain opset " + std::to_string(*version));
  if (*version > kMaxOpset) {
    throw UnsupportedError("the model imports ONNX opset " + std::to_string(*version) +
                           "; the converter supports opsets up to " + std::to_string(kMaxOpset) +
                           " (export with opset 17 or lower)");
  }
  return version;
}

// Every unsupported op type with its nodes, in order of first appearance, for one error.
class UnsupportedOps {
 public:
  void add(const std::string& what, const std::string& node) {
    for (auto& [key, nodes] : entries_) {
      if (key == what) {
        nodes.push_back(node);
        return;
      }
    }
    entries_.push_back({what, {node}});
  }

  void throw_if_any() const {
    if (entries_.empty()) return;
    constexpr size_t kMaxNamesShown = 50;
    std::string message = "unsupported ops: ";
    for (size_t e = 0; e < entries_.size(); ++e) {
      const auto& [what, nodes] = entries_[e];
      message += (e ? "; " : "") + what + (nodes.size() == 1 ? " (node " : " (" + std::to_string(nodes.size()) + " nodes: ");
      for (size_t k = 0; k < nodes.size() && k < kMaxNamesShown; ++k) message += (k ? ", '" : "'") + nodes[k] + "'";
      if (nodes.size() > kMaxNamesShown) message += ", and " + std::to_string(nodes.size() - kMaxNamesShown) + " more";
      message += ")";
    }
    throw UnsupportedError(message);
  }

 private:
  std::vector<std::pair<std::string, std::vector<std::string>>> entries_;
};

// The versions the model imports of domains other than the default one.
std::map<std::string, int64_t> other_domain_imports(const onnx::ModelProto& model) {
  std::map<std::string, int64_t> imports;
  for (const onnx::OperatorSetIdProto& import : model.opset_import()) {
    if (is_default_domain(import.domain())) continue;
    check(imports.emplace(import.domain(), import.version()).second,
          "the model imports domain '" + import.domain() + "' twice");
  }
  return imports;
}

// The op of our IR a node of another domain maps to; nullopt without a rule for it or when
// the model does not import the domain at the rule's version.
std::optional<std::string> custom_op(const onnx::NodeProto& node, const std::map<std::string, int64_t>& imports) {
  const CustomOpRule* rule = find_custom_op_rule(node.domain(), node.op_type());
  if (!rule) return std::nullopt;
  const auto import = imports.find(node.domain());
  if (import == imports.end() || import->second != rule->domain_version) return std::nullopt;
  return std::string(rule->ir_op);
}

void check_graph_ops_supported(const onnx::GraphProto& g, std::optional<int64_t> opset,
                               const std::map<std::string, int64_t>& imports) {
  const graph::OpRegistry& registry = graph::OpRegistry::global();
  UnsupportedOps unsupported;
  for (int k = 0; k < g.node_size(); ++k) {
    const onnx::NodeProto& node = g.node(k);
    const std::string& op = node.op_type();
    const std::string name = node_name(node, static_cast<size_t>(k));
    check(!op.empty(), "node '" + name + "' has no op type");
    if (node.domain() == kOmniDomain) {
      if (!registry.find(op)) unsupported.add(op + " (domain " + kOmniDomain + ")", name);
      continue;
    }
    if (!is_default_domain(node.domain())) {
      if (custom_op(node, imports)) continue;
      const CustomOpRule* rule = find_custom_op_rule(node.domain(), op);
      const auto import = imports.find(node.domain());
      if (rule && import == imports.end()) {
        unsupported.add(op + " (domain '" + node.domain() + "', which the model does not import)", name);
      } else if (rule) {
        unsupported.add(op + " (domain '" + node.domain() + "' version " + std::to_string(import->second) +
                            "; the converter takes version " + std::to_string(rule->domain_version) + ")",
                        name);
      } else {
        unsupported.add(op + " (domain '" + node.domain() + "')", name);
      }
      continue;
    }
    check(opset.has_value(), "node '" + name + "' (" + op + ") is in the default ONNX domain, which the model does not import");
    if (op == "Constant") continue;  // becomes a constant, whatever its version
    if (!registry.find(op)) {
      unsupported.add(op, name);
      continue;
    }
    const int version = onnx_op_version(op, *opset);
    if (version == 0) {
      unsupported.add(op + " (not an op of ONNX opset " + std::to_string(*opset) + ")", name);
      continue;
    }
    const int latest = onnx_op_version(op, kMaxOpset);
    const OpRule* rule = find_op_rule(op);
    if (version != latest && (!rule || version < rule->oldest_version)) {
      unsupported.add(op + "-" + std::to_string(version) + " (of opset " + std::to_string(*opset) +
                          "; the converter takes versions " + std::to_string(rule ? rule->oldest_version : latest) +
                          " and later)",
                      name);
    }
  }
  unsupported.throw_if_any();
}

// The shape of a graph input: the declared one, or the override (whose rank and static dims
// must agree with the declared ones).
graph::Shape input_shape(const onnx::ValueInfoProto& input, const onnx::TypeProto::Tensor& type,
                         const ConvertOptions& options) {
  const std::string what = "graph input '" + input.name() + "'";
  const auto override_it = options.input_shapes.find(input.name());
  const graph::Shape* override_shape = override_it == options.input_shapes.end() ? nullptr : &override_it->second;
  if (override_shape) {
    try {
      graph::numel(*override_shape);
    } catch (const Error& e) {
      throw Error(what + ": the shape given for it: " + e.what());
    }
  }
  if (!type.has_shape()) {
    if (override_shape) return *override_shape;
    throw UnsupportedError(what + " has no declared shape; give it a static one (omni-convert --input-shape " +
                           input.name() + "=d0,d1,...)");
  }
  graph::Shape shape;
  std::string dynamic;
  for (int d = 0; d < type.shape().dim_size(); ++d) {
    const onnx::TensorShapeProto::Dimension& dim = type.shape().dim(d);
    if (dim.has_dim_value()) {
      check(dim.dim_value() >= 0, what + ": dim " + std::to_string(d) + " is negative (" + std::to_string(dim.dim_value()) + ")");
      shape.push_back(dim.dim_value());
    } else {
      shape.push_back(-1);
      if (dynamic.empty()) {
        dynamic = "dim " + std::to_string(d) + (dim.dim_param().empty() ? "" : " ('" + dim.dim_param() + "')");
      }
    }
  }
  if (override_shape) {
    bool agrees = override_shape->size() == shape.size();
    for (size_t d = 0; agrees && d < shape.size(); ++d) agrees = shape[d] < 0 || shape[d] == (*override_shape)[d];
    check(agrees, what + ": the shape given for it, " + graph::to_string(*override_shape) +
                      ", does not fit its declared shape " + graph::to_string(shape) + " (-1: dynamic)");
    return *override_shape;
  }
  if (!dynamic.empty()) {
    throw UnsupportedError(what + " has a dynamic " + dynamic + " in its shape " + graph::to_string(shape) +
                           " (-1: dynamic); shapes are static here: give it one (omni-convert --input-shape " +
                           input.name() + "=d0,d1,...)");
  }
  graph::numel(shape);
  return shape;
}

const onnx::TypeProto::Tensor& tensor_type(const onnx::ValueInfoProto& info, const std::string& what) {
  check(info.has_type(), what + " has no type");
  const onnx::TypeProto& type = info.type();
  if (type.has_tensor_type()) return type.tensor_type();
  const char* kind = type.has_sequence_type() ? "a sequence" : type.has_map_type() ? "a map"
                     : type.has_optional_type() ? "an optional" : type.has_sparse_tensor_type() ? "a sparse tensor"
                                                                                               : "not a tensor";
  throw UnsupportedError(what + " is " + kind + "; only tensors are supported");
}

// A Constant node's one value attribute as a tensor.
Tensor constant_node_value(const onnx::NodeProto& node, const std::string& where, const std::string& model_dir) {
  check(node.input_size() == 0, where + ": takes no inputs, has " + std::to_string(node.input_size()));
  check(node.output_size() == 1 && !node.output(0).empty(), where + ": needs exactly one output");
  check(node.attribute_size() == 1, where + ": needs exactly one value attribute, has " + std::to_string(node.attribute_size()));
  const onnx::AttributeProto& a = node.attribute(0);
  if (a.name() == "sparse_value" || a.name() == "value_string" || a.name() == "value_strings") {
    throw UnsupportedError(where + ": attribute '" + a.name() + "' is not supported");
  }
  const graph::AttrValue value = convert_attribute(a, where, model_dir);
  auto wrong_kind = [&]() { return Error(where + ": attribute '" + a.name() + "' has the wrong kind"); };
  Tensor t;
  if (a.name() == "value") {
    const auto* tensor = std::get_if<graph::TensorAttr>(&value);
    if (!tensor) throw wrong_kind();
    return Tensor{tensor->dtype, tensor->shape, tensor->data};
  } else if (a.name() == "value_float" || a.name() == "value_floats") {
    std::vector<float> floats;
    if (const float* f = std::get_if<float>(&value); f && a.name() == "value_float") {
      floats = {*f};
    } else if (const auto* fs = std::get_if<std::vector<float>>(&value); fs && a.name() == "value_floats") {
      floats = *fs;
      t.shape = {static_cast<int64_t>(fs->size())};
    } else {
      throw wrong_kind();
    }
    t.dtype = DType::kFloat32;
    t.data = graph::TensorData::copy_of(std::span<const float>(floats));
  } else if (a.name() == "value_int" || a.name() == "value_ints") {
    std::vector<int64_t> ints;
    if (const int64_t* i = std::get_if<int64_t>(&value); i && a.name() == "value_int") {
      ints = {*i};
    } else if (const auto* is = std::get_if<std::vector<int64_t>>(&value); is && a.name() == "value_ints") {
      ints = *is;
      t.shape = {static_cast<int64_t>(is->size())};
    } else {
      throw wrong_kind();
    }
    t.dtype = DType::kInt64;
    t.data = graph::TensorData::copy_of(std::span<const int64_t>(ints));
  } else {
    throw Error(where + ": unknown attribute '" + a.name() + "'");
  }
  return t;
}

void convert_node(const onnx::NodeProto& proto, size_t index, std::optional<int64_t> opset,
                  const std::map<std::string, int64_t>& imports, GraphBuilder& b, const std::string& model_dir) {
  graph::Node node;
  node.op = proto.op_type();
  node.name = node_name(proto, index);
  if (std::optional<std::string> ir_op = custom_op(proto, imports)) node.op = std::move(*ir_op);
  const std::string where = node.label();
  const bool default_domain = is_default_domain(proto.domain());
  if (default_domain && node.op == "Constant") {
    Tensor value = constant_node_value(proto, where, model_dir);  // checks it has one output
    b.define_constant(proto.output(0), std::move(value), where);
    return;
  }
  for (const std::string& input : proto.input()) {
    if (input.empty()) {
      node.inputs.push_back(graph::kNoValue);  // an omitted optional input
      continue;
    }
    const graph::ValueId id = b.find(input);
    check(id != graph::kNoValue, where + ": input '" + input +
                                     "' is not defined before this node (by a graph input, an initializer or an "
                                     "earlier node: ONNX nodes must be in topological order)");
    node.inputs.push_back(id);
  }
  while (!node.inputs.empty() && node.inputs.back() == graph::kNoValue) node.inputs.pop_back();
  node.attrs = convert_attributes(proto, where, model_dir);

  int outputs = proto.output_size();
  while (outputs > 0 && proto.output(outputs - 1).empty()) --outputs;  // omitted trailing optional outputs
  for (int k = 0; k < outputs; ++k) {
    const std::string& output = proto.output(k);
    // Our IR has no omitted outputs in the middle: such an output gets a value nobody reads.
    node.outputs.push_back(output.empty() ? b.add_intermediate(node.name + "/unused_output_" + std::to_string(k))
                                          : b.define_value(output, where));
  }

  std::vector<graph::Node> nodes;
  if (default_domain) {
    const int version = onnx_op_version(node.op, *opset);
    const OpRule* rule = find_op_rule(node.op);
    if (rule && rule->upgrade) {
      nodes = rule->upgrade(std::move(node), version, b);
    }
  }
  if (nodes.empty()) nodes.push_back(std::move(node));
  for (graph::Node& n : nodes) b.add_node(std::move(n));
}

// The inferred dtype and shape of a graph output must agree with what the ONNX file declares.
void check_declared_output(const onnx::ValueInfoProto& declared, const graph::Value& value) {
  const std::string what = "graph output '" + declared.name() + "'";
  if (!declared.has_type()) return;
  const onnx::TypeProto::Tensor& type = tensor_type(declared, what);
  if (type.elem_type() != onnx::TensorProto::UNDEFINED) {
    const DType dtype = dtype_from_onnx(type.elem_type(), what);
    check(dtype == value.dtype, what + " is declared " + std::string(dtype_name(dtype)) + " but converts to " +
                                    std::string(dtype_name(value.dtype)));
  }
  if (!type.has_shape()) return;
  bool agrees = type.shape().dim_size() == static_cast<int>(value.shape.size());
  for (int d = 0; agrees && d < type.shape().dim_size(); ++d) {
    const auto& dim = type.shape().dim(d);
    agrees = !dim.has_dim_value() || dim.dim_value() == value.shape[d];
  }
  std::string declared_shape = "[";
  for (int d = 0; d < type.shape().dim_size(); ++d) {
    const auto& dim = type.shape().dim(d);
    declared_shape += (d ? ", " : "") + (dim.has_dim_value() ? std::to_string(dim.dim_value()) : std::string("?"));
  }
  check(agrees, what + " is declared with shape " + declared_shape + "] but converts to " + graph::to_string(value.shape));
}

}  // namespace

onnx::ModelProto parse_model(std::span<const std::byte> bytes) {
  check(bytes.size() <= static_cast<size_t>(INT_MAX),
        "the ONNX data is " + std::to_string(bytes.size()) +
            " bytes; protobuf reads at most 2 GiB (store the weights as external data)");
  onnx::ModelProto model;
  check(model.ParseFromArray(bytes.data(), static_cast<int>(bytes.size())),
        "not a valid ONNX model: the protobuf data is truncated or corrupted");
  return model;
}

onnx::ModelProto read_model(const std::string& path) {
  std::error_code ec;
  check(std::filesystem::is_regular_file(path, ec), "cannot open '" + path + "': not a readable file");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  check(!ec, "cannot read the size of '" + path + "': " + ec.message());
  check(size <= static_cast<uintmax_t>(INT_MAX),
        "'" + path + "' is " + std::to_string(size) + " bytes; protobuf reads at most 2 GiB (store the weights as external data)");
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  check(in.good() || bytes.empty(), "cannot read '" + path + "'");
  try {
    return parse_model(bytes);
  } catch (const Error& e) {
    throw Error("'" + path + "': " + e.what());
  }
}

void check_ops_supported(const onnx::ModelProto& model) {
  check(model.has_graph(), "the ONNX model has no graph");
  check_graph_ops_supported(model.graph(), default_opset(model), other_domain_imports(model));
}

graph::Graph convert_model(const onnx::ModelProto& model, const ConvertOptions& options) {
  check(model.has_graph(), "the ONNX model has no graph");
  const onnx::GraphProto& g = model.graph();
  const std::optional<int64_t> opset = default_opset(model);
  const std::map<std::string, int64_t> imports = other_domain_imports(model);
  check_graph_ops_supported(g, opset, imports);
  if (g.sparse_initializer_size() > 0) {
    throw UnsupportedError("sparse initializers are not supported ('" + g.sparse_initializer(0).values().name() + "', ...)");
  }

  // Names the file defines: the values the converter adds must not take them.
  std::unordered_set<std::string> reserved;
  for (const auto& t : g.initializer()) reserved.insert(t.name());
  for (const auto& v : g.input()) reserved.insert(v.name());
  for (const auto& n : g.node()) reserved.insert(n.output().begin(), n.output().end());
  std::unordered_set<std::string> consumed;
  for (const auto& n : g.node()) consumed.insert(n.input().begin(), n.input().end());
  for (const auto& v : g.output()) consumed.insert(v.name());
  GraphBuilder b(std::move(reserved), std::move(consumed));

  std::unordered_set<std::string> initializers;
  for (int k = 0; k < g.initializer_size(); ++k) {
    const onnx::TensorProto& t = g.initializer(k);
    check(!t.name().empty(), "initializer #" + std::to_string(k) + " has no name");
    const std::string what = "initializer '" + t.name() + "'";
    b.define_constant(t.name(), decode_tensor(t, what, options.model_dir), what);
    initializers.insert(t.name());
  }
  // A shape for a name that is no input is a typo: say so before complaining about dynamic dims.
  std::unordered_set<std::string> inputs;
  for (const onnx::ValueInfoProto& input : g.input()) {
    if (!initializers.count(input.name())) inputs.insert(input.name());
  }
  for (const auto& [name, shape] : options.input_shapes) {
    check(!initializers.count(name), "a shape is given for '" + name + "', which is an initializer, not a graph input");
    if (!inputs.count(name)) {
      std::string known;
      for (const onnx::ValueInfoProto& input : g.input()) {
        if (inputs.count(input.name())) known += (known.empty() ? "" : ", ") + input.name();
      }
      throw Error("a shape is given for '" + name + "', but the model has no such input (it has: " + known + ")");
    }
  }
  for (const onnx::ValueInfoProto& input : g.input()) {
    // Before IR version 4 every initializer is also listed as an input; it stays a constant.
    if (initializers.count(input.name())) continue;
    const std::string what = "graph input '" + input.name() + "'";
    const onnx::TypeProto::Tensor& type = tensor_type(input, what);
    const DType dtype = dtype_from_onnx(type.elem_type(), what);
    b.define_input(input.name(), dtype, input_shape(input, type, options));
  }

  for (int k = 0; k < g.node_size(); ++k) {
    convert_node(g.node(k), static_cast<size_t>(k), opset, imports, b, options.model_dir);
  }

  graph::Graph& graph = b.graph();
  check(g.output_size() > 0, "the ONNX graph has no outputs");
  for (const onnx::ValueInfoProto& output : g.output()) {
    const graph::ValueId id = b.find(output.name());
    check(id != graph::kNoValue, "graph output '" + output.name() + "' is not defined by any node, input or initializer");
    graph.outputs.push_back(id);
  }

  graph.metadata["producer"] = std::string("omni-convert");
  graph.metadata["model_name"] = g.name();
  graph.metadata["onnx_producer_name"] = model.producer_name();
  graph.metadata["onnx_producer_version"] = model.producer_version();
  graph.metadata["onnx_opset"] = opset.value_or(0);
  graph.metadata["onnx_ir_version"] = static_cast<int64_t>(model.ir_version());
  copy_metadata_props(model, graph.metadata);

  // Our shapes are static: fold what the exporter computes from shapes at run time (the
  // Shape/Gather/Concat chains feeding Reshape and Slice) while inferring them.
  const ReferenceNodeEvaluator evaluator;
  graph::PassOptions fold;
  fold.evaluator = &evaluator;
  graph::fold_constants(graph, fold);
  graph::infer_shapes(graph);
  for (int k = 0; k < g.output_size(); ++k) check_declared_output(g.output(k), graph.value(graph.outputs[k]));
  return std::move(graph);
}

graph::Graph convert_file(const std::string& path, ConvertOptions options) {
  if (options.model_dir.empty()) {
    const std::filesystem::path parent = std::filesystem::path(path).parent_path();
    options.model_dir = parent.empty() ? "." : parent.string();
  }
  return convert_model(read_model(path), options);
}

}  // namespace omni::onnx_import
