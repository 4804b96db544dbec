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

// Version 1 of many ops carries consumed_inputs, an in-place hint of the old runtime with no
// meaning for the result.
void drop_consumed_inputs(graph::Node& node) { node.attrs.erase("consumed_inputs"); }

// Ops whose legacy versions differ from the latest only in consumed_inputs and in requiring
// equal input shapes (a subset of numpy broadcasting): Max, Min, Sum, Mean before 8.
std::vector<graph::Node> upgrade_consumed_inputs(graph::Node node, int, GraphBuilder&) {
  drop_consumed_inputs(node);
  return {std::move(node)};
}

// Add, Sub, Mul, Div and Pow before 7 broadcast only when broadcast = 1, and then B alone,
// onto A's dims from `axis` on (default: A's last dims, numpy's alignment). Numpy
// broadcasting takes the same B once it is reshaped with ones after its dims for the rest
// of A's; without broadcast the shapes must be equal, which numpy broadcasting agrees with.
std::vector<graph::Node> upgrade_legacy_broadcast(graph::Node node, int version, GraphBuilder& b) {
  if (version >= 7) return {std::move(node)};
  drop_consumed_inputs(node);
  const std::string label = version_label(node, version);
  const bool broadcast = node.attr_int("broadcast", 0) != 0;
  const bool has_axis = node.find_attr("axis") != nullptr;
  const int64_t axis_attr = node.attr_int("axis", 0);
  node.attrs.erase("broadcast");
  node.attrs.erase("axis");
  check(node.inputs.size() == 2 && node.inputs[0] != graph::kNoValue && node.inputs[1] != graph::kNoValue,
        label + ": needs two inputs");
  const graph::Shape a = b.inferred(node.inputs[0]).shape;
  const graph::Shape bs = b.inferred(node.inputs[1]).shape;
  if (!broadcast) {
    check(a == bs, label + ": inputs of shapes " + graph::to_string(a) + " and " + graph::to_string(bs) +
                       " without broadcast = 1 (this version broadcasts only when asked)");
    return {std::move(node)};
  }
  const auto rank_a = static_cast<int64_t>(a.size()), rank_b = static_cast<int64_t>(bs.size());
  check(rank_b <= rank_a, label + ": B " + graph::to_string(bs) + " has more dims than A " + graph::to_string(a));
  const int64_t axis = has_axis ? graph::normalize_axis(axis_attr, rank_a, label) : rank_a - rank_b;
  check(axis + rank_b <= rank_a, label + ": B " + graph::to_string(bs) + " does not fit A " + graph::to_string(a) +
                                     " from axis " + std::to_string(axis));
  for (int64_t i = 0; i < rank_b; ++i) {
    check(bs[i] == a[axis + i] || bs[i] == 1, label + ": B " + graph::to_string(bs) + " does not match A " +
                                                  graph::to_string(a) + " from axis " + std::to_string(axis));
  }
  if (axis + rank_b == rank_a) return {std::move(node)};
  graph::Shape aligned = bs;
  aligned.resize(static_cast<size_t>(rank_a - axis), 1);
  const graph::ValueId reshaped = b.add_intermediate(node.name + "/aligned_b");
  graph::Node reshape{"Reshape", node.name + "/align_b", {node.inputs[1], b.add_int64_constant(node.name + "/b_shape", aligned)},
                      {reshaped}, {}};
  node.inputs[1] = reshaped;
  return {std::move(reshape), std::move(node)};
}

// Gemm before 7 has a broadcast attribute for C (0: C must be [M, N]); 7 always broadcasts C.
std::vector<graph::Node> upgrade_gemm(graph::Node node, int version, GraphBuilder&) {
  if (version < 7) node.attrs.erase("broadcast");
  drop_consumed_inputs(node);
  return {std::move(node)};
}

// BatchNormalization with training_mode = 1 (14 on) normalizes with the batch's own
// statistics (mean and biased variance over every axis but the channel) and also outputs
// updated running statistics. When nothing reads those (omitted, or outputs nobody uses, as
// PyTorch's export of a model in train mode writes them), Y is all the node gives: lowered
// to ReduceMean, Sub, Mul, Add, Sqrt, Div and the per-channel scale and bias. The running
// statistics inputs are then unused.
std::vector<graph::Node> lower_training_batch_norm(graph::Node node, const std::string& label, GraphBuilder& b) {
  for (size_t k = 1; k < node.outputs.size(); ++k) {
    if (b.consumed(node.outputs[k])) {
      throw UnsupportedError(label + ": training_mode = 1 with its running statistics (output " + std::to_string(k) +
                             ") read by the graph is not supported: only Y converts");
    }
  }
  check(node.inputs.size() == 5 && node.inputs[0] != graph::kNoValue, label + ": needs X, scale, B, mean and var");
  const graph::Shape x = b.inferred(node.inputs[0]).shape;
  check(x.size() >= 2, label + ": X must be [N, C, ...], got " + graph::to_string(x));
  std::vector<int64_t> axes = {0};
  graph::Shape channel(x.size(), 1);
  channel[1] = x[1];
  for (int64_t d = 2; d < static_cast<int64_t>(x.size()); ++d) axes.push_back(d);
  const float epsilon = node.attr_float("epsilon", 1e-5f);
  const std::string& n = node.name;
  const auto value = [&](const char* what) { return b.add_intermediate(n + "/" + what); };
  const graph::ValueId mean = value("batch_mean"), centered = value("centered"), squared = value("squared"),
                       var = value("batch_var"), var_eps = value("var_eps"), deviation = value("deviation"),
                       normalized = value("normalized"), scale = value("scale"), scaled = value("scaled"),
                       bias = value("bias");
  const graph::ValueId channel_shape = b.add_int64_constant(n + "/channel_shape", channel);
  const graph::Attributes reduce = {{"axes", axes}, {"keepdims", int64_t{1}}};
  return {
      {"ReduceMean", n + "/batch_mean", {node.inputs[0]}, {mean}, reduce},
      {"Sub", n + "/center", {node.inputs[0], mean}, {centered}, {}},
      {"Mul", n + "/square", {centered, centered}, {squared}, {}},
      {"ReduceMean", n + "/batch_var", {squared}, {var}, reduce},
      {"Add", n + "/add_epsilon", {var, b.add_float_scalar(n + "/epsilon", epsilon)}, {var_eps}, {}},
      {"Sqrt", n + "/deviation", {var_eps}, {deviation}, {}},
      {"Div", n + "/normalize", {centered, deviation}, {normalized}, {}},
      {"Reshape", n + "/scale_per_channel", {node.inputs[1], channel_shape}, {scale}, {}},
      {"Mul", n + "/scale", {normalized, scale}, {scaled}, {}},
      {"Reshape", n + "/bias_per_channel", {node.inputs[2], channel_shape}, {bias}, {}},
      {"Add", n + "/add_bias", {scaled, bias}, {node.outputs[0]}, {}},
  };
}

// BatchNormalization before 9: is_test (before 7; 0 asks for training statistics) and
// spatial (1, the default: one mean per channel, as from 9 on; 0: per element); from 14 on
// training_mode (lower_training_batch_norm).
std::vector<graph::Node> upgrade_batch_norm(graph::Node node, int version, GraphBuilder& b) {
  const std::string label = version_label(node, version);
  if (version >= 14 && node.attr_int("training_mode", 0) != 0) return lower_training_batch_norm(std::move(node), label, b);
  if (version >= 9) return {std::move(node)};
  drop_consumed_inputs(node);
  if (version < 7 && node.attr_int("is_test", 0) == 0) {
    throw UnsupportedError(label + ": is_test = 0 (training mode) is not supported: export in eval mode");
  }
  if (node.attr_int("spatial", 1) == 0) {
    throw UnsupportedError(label + ": spatial = 0 (statistics per element, not per channel) is not supported");
  }
  node.attrs.erase("is_test");
  node.attrs.erase("spatial");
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
// semantics we do not rewrite (Concat's optional axis before 4, Reshape's shape attribute
// before 5, the activations' consumed_inputs before 6, ...).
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
    {"Pow", 1, upgrade_legacy_broadcast},
    {"Add", 1, upgrade_legacy_broadcast},
    {"Sub", 1, upgrade_legacy_broadcast},
    {"Mul", 1, upgrade_legacy_broadcast},
    {"Div", 1, upgrade_legacy_broadcast},
    {"Equal", 7},
    {"Min", 1, upgrade_consumed_inputs},
    {"Max", 1, upgrade_consumed_inputs},
    {"Sum", 1, upgrade_consumed_inputs},
    {"Mean", 1, upgrade_consumed_inputs},
    {"Clip", 6, upgrade_clip},
    {"Conv", 1},
    {"BatchNormalization", 1, upgrade_batch_norm},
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
    {"Gemm", 1, upgrade_gemm},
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
    {"LSTM", 7},  // 14 added the layout attribute (default 0, as 7 computes)
    {"GRU", 7},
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
