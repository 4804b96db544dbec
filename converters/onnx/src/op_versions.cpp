#include "op_versions.h"

#include <algorithm>
#include <variant>

#include <onnx/defs/schema.h>

#include "omni/error.h"
#include "omni/graph/shape.h"

namespace omni::onnx_import {

namespace {

std::string version_label(const graph::Node& node, int version) {
  return node.op + "-" + std::to_string(version) + " '" + node.name + "'";
}

// Moves an attribute of older versions into input `index` as a constant (how opset 13 and
// later take Squeeze's axes, Split's split, ...). An absent attribute leaves the input absent.
void move_attr_to_input(graph::Node& node, int version, const std::string& attr, size_t index, GraphBuilder& b) {
  auto it = node.attrs.find(attr);
  if (it == node.attrs.end()) return;
  check(node.inputs.size() <= index, version_label(node, version) + ": takes '" + attr + "' as an attribute, but has " +
                                         std::to_string(node.inputs.size()) + " inputs");
  graph::ValueId constant = graph::kNoValue;
  if (const auto* ints = std::get_if<std::vector<int64_t>>(&it->second)) {
    constant = b.add_int64_constant(node.name + "/" + attr, *ints);
  } else if (const float* f = std::get_if<float>(&it->second)) {
    constant = b.add_float_scalar(node.name + "/" + attr, *f);
  } else {
    throw Error(version_label(node, version) + ": attribute '" + attr + "' has kind " +
                std::string(graph::attr_type_name(graph::type_of(it->second))));
  }
  node.attrs.erase(it);
  node.inputs.resize(index, graph::kNoValue);
  node.inputs.push_back(constant);
}

std::vector<graph::Node> upgrade_axes(graph::Node node, int version, GraphBuilder& b) {
  if (version >= 13) return {std::move(node)};
  // Squeeze and ReduceSum read an empty axes list as "none given" (all ones / all axes).
  if (node.op != "Unsqueeze") {
    const auto* axes = node.find_attr("axes");
    const auto* ints = axes ? std::get_if<std::vector<int64_t>>(axes) : nullptr;
    if (ints && ints->empty()) node.attrs.erase("axes");
  }
  move_attr_to_input(node, version, "axes", 1, b);
  return {std::move(node)};
}

std::vector<graph::Node> upgrade_split(graph::Node node, int version, GraphBuilder& b) {
  if (version < 13) move_attr_to_input(node, version, "split", 1, b);
  return {std::move(node)};
}

std::vector<graph::Node> upgrade_slice(graph::Node node, int version, GraphBuilder& b) {
  if (version < 10) {
    // Slice-1 has starts/ends/axes attributes; the data is its only input.
    if (node.find_attr("axes")) {
      check(node.find_attr("starts") && node.find_attr("ends"),
            version_label(node, version) + ": needs both 'starts' and 'ends'");
    }
    move_attr_to_input(node, version, "starts", 1, b);
    move_attr_to_input(node, version, "ends", 2, b);
    move_attr_to_input(node, version, "axes", 3, b);
  }
  return {std::move(node)};
}

std::vector<graph::Node> upgrade_clip(graph::Node node, int version, GraphBuilder& b) {
  if (version < 11) {
    // Clip-6's bounds default to the float range: an absent bound is an absent input.
    const bool has_max = node.find_attr("max") != nullptr;
    move_attr_to_input(node, version, "min", 1, b);
    if (has_max) {
      node.inputs.resize(std::max<size_t>(node.inputs.size(), 2), graph::kNoValue);
      move_attr_to_input(node, version, "max", 2, b);
    }
  }
  return {std::move(node)};
}

std::vector<graph::Node> upgrade_dropout(graph::Node node, int version, GraphBuilder& b) {
  if (version < 12) move_attr_to_input(node, version, "ratio", 1, b);
  return {std::move(node)};
}

// Pad before 11 takes pads and the constant value as attributes (Pad-1 called pads
// "paddings": not taken).
std::vector<graph::Node> upgrade_pad(graph::Node node, int version, GraphBuilder& b) {
  if (version < 11) {
    check(node.find_attr("pads") != nullptr, version_label(node, version) + ": has no 'pads' attribute");
    move_attr_to_input(node, version, "pads", 1, b);
    move_attr_to_input(node, version, "value", 2, b);
  }
  return {std::move(node)};
}

// Softmax, LogSoftmax and Hardmax before 13 flatten their input to 2-D at `axis` (default 1)
// and normalize each row; from 13 on they work along the one `axis` (default -1). Along the
// last axis both agree; otherwise Flatten + the op over axis 1 + Reshape back is the old one.
std::vector<graph::Node> upgrade_softmax_2d(graph::Node node, int version, GraphBuilder& b) {
  if (version >= 13 || node.inputs.size() != 1 || node.outputs.size() != 1 || node.inputs[0] == graph::kNoValue) {
    return {std::move(node)};
  }
  const graph::Shape shape = b.inferred(node.inputs[0]).shape;
  const auto rank = static_cast<int64_t>(shape.size());
  const int64_t axis = graph::normalize_axis(node.attr_int("axis", 1), rank, version_label(node, version));
  node.attrs["axis"] = rank - 1 == axis ? axis : int64_t{1};
  if (axis == rank - 1) return {std::move(node)};

  const graph::ValueId input = node.inputs[0];
  const graph::ValueId output = node.outputs[0];
  const graph::ValueId flat = b.add_intermediate(node.name + "/flat");
  const graph::ValueId rows = b.add_intermediate(node.name + "/rows");
  const graph::ValueId target_shape = b.add_int64_constant(node.name + "/shape", shape);
  graph::Node flatten{"Flatten", node.name + "/flatten", {input}, {flat}, {{"axis", axis}}};
  graph::Node reshape{"Reshape", node.name + "/reshape", {rows, target_shape}, {output}, {}};
  node.inputs = {flat};
  node.outputs = {rows};
  return {std::move(flatten), std::move(node), std::move(reshape)};
}

// The core op set (see issue 2). Ops with a oldest_version > 1 had legacy versions whose
// semantics we do not rewrite (consumed_inputs, the broadcast/axis attributes of binary ops
// before 7, BatchNormalization's spatial before 9, Concat's optional axis before 4, ...).
constexpr OpRule kRules[] = {
    {"Relu", 6},
    {"LeakyRelu", 6},
    {"Sigmoid", 6},
    {"HardSigmoid", 6},
    {"HardSwish", 14},
    {"Tanh", 6},
    {"Erf", 9},
    {"Exp", 6},
    {"Neg", 6},
    {"Reciprocal", 6},
    {"Sqrt", 6},
    {"Pow", 7},
    {"Add", 7},
    {"Sub", 7},
    {"Mul", 7},
    {"Div", 7},
    {"Equal", 7},
    {"Min", 8},
    {"Max", 8},
    {"Sum", 8},
    {"Mean", 8},
    {"Clip", 6, upgrade_clip},
    {"Conv", 1},
    {"BatchNormalization", 9},
    {"MaxPool", 1},
    {"AveragePool", 1},
    {"GlobalAveragePool", 1},
    {"GlobalMaxPool", 1},
    {"ReduceMean", 1},
    {"ReduceMax", 1},
    {"ReduceSum", 1, upgrade_axes},
    {"Softmax", 1, upgrade_softmax_2d},
    {"LogSoftmax", 1, upgrade_softmax_2d},
    {"Hardmax", 1, upgrade_softmax_2d},
    {"LayerNormalization", 17},
    {"MatMul", 1},
    {"Gemm", 7},
    {"Transpose", 1},
    {"Reshape", 5},
    {"Flatten", 1},
    {"Concat", 4},
    {"Split", 2, upgrade_split},
    {"Slice", 1, upgrade_slice},
    {"Gather", 1},
    {"Squeeze", 1, upgrade_axes},
    {"Unsqueeze", 1, upgrade_axes},
    {"Expand", 8},
    {"Where", 9},
    {"Cast", 6},
    {"Shape", 1},
    {"ConstantOfShape", 9},
    {"Identity", 1},
    {"Dropout", 7, upgrade_dropout},
    {"Pad", 2, upgrade_pad},
};

// The OmniAdapt policy's DABN (converters/torch/README.md, graph/ops/dabn.cpp).
constexpr CustomOpRule kCustomRules[] = {
    {"omniadapt", 1, "DABN", "DABN"},
};

}  // namespace

const CustomOpRule* find_custom_op_rule(std::string_view domain, std::string_view op) {
  const auto it = std::find_if(std::begin(kCustomRules), std::end(kCustomRules),
                               [&](const CustomOpRule& r) { return r.domain == domain && r.op == op; });
  return it == std::end(kCustomRules) ? nullptr : &*it;
}

const OpRule* find_op_rule(std::string_view op) {
  const auto it = std::find_if(std::begin(kRules), std::end(kRules), [&](const OpRule& r) { return r.op == op; });
  return it == std::end(kRules) ? nullptr : &*it;
}

int onnx_op_version(const std::string& op, int64_t opset) {
  const onnx::OpSchema* schema = onnx::OpSchemaRegistry::Schema(op, static_cast<int>(opset), onnx::ONNX_DOMAIN);
  return schema && !schema->Deprecated() ? schema->SinceVersion() : 0;
}

}  // namespace omni::onnx_import
