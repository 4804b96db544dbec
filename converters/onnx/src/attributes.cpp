#include "attributes.h"

#include "omni/onnx_import/convert.h"

namespace omni::onnx_import {

namespace {

using AttrKind = onnx::AttributeProto::AttributeType;

// Old models may leave `type` unset; then the filled field says what the attribute is.
AttrKind kind_of(const onnx::AttributeProto& a) {
  if (a.type() != onnx::AttributeProto::UNDEFINED) return a.type();
  if (a.has_f()) return onnx::AttributeProto::FLOAT;
  if (a.has_i()) return onnx::AttributeProto::INT;
  if (a.has_s()) return onnx::AttributeProto::STRING;
  if (a.has_t()) return onnx::AttributeProto::TENSOR;
  if (a.has_g()) return onnx::AttributeProto::GRAPH;
  if (a.has_sparse_tensor()) return onnx::AttributeProto::SPARSE_TENSOR;
  if (a.floats_size()) return onnx::AttributeProto::FLOATS;
  if (a.ints_size()) return onnx::AttributeProto::INTS;
  if (a.strings_size()) return onnx::AttributeProto::STRINGS;
  if (a.tensors_size()) return onnx::AttributeProto::TENSORS;
  if (a.graphs_size()) return onnx::AttributeProto::GRAPHS;
  return onnx::AttributeProto::UNDEFINED;
}

std::string kind_name(AttrKind kind) {
  return onnx::AttributeProto::AttributeType_IsValid(kind) ? onnx::AttributeProto::AttributeType_Name(kind)
                                                           : "code " + std::to_string(static_cast<int>(kind));
}

}  // namespace

graph::AttrValue convert_attribute(const onnx::AttributeProto& a, const std::string& where, const std::string& model_dir) {
  const std::string what = where + ": attribute '" + a.name() + "'";
  if (!a.ref_attr_name().empty()) {
    throw UnsupportedError(what + " refers to function attribute '" + a.ref_attr_name() + "', which is not supported");
  }
  switch (const AttrKind kind = kind_of(a)) {
    case onnx::AttributeProto::INT: return a.i();
    case onnx::AttributeProto::FLOAT: return a.f();
    case onnx::AttributeProto::STRING: return a.s();
    case onnx::AttributeProto::INTS: return std::vector<int64_t>(a.ints().begin(), a.ints().end());
    case onnx::AttributeProto::FLOATS: return std::vector<float>(a.floats().begin(), a.floats().end());
    case onnx::AttributeProto::STRINGS: return std::vector<std::string>(a.strings().begin(), a.strings().end());
    case onnx::AttributeProto::TENSOR: {
      Tensor t = decode_tensor(a.t(), what, model_dir);
      return graph::TensorAttr{t.dtype, std::move(t.shape), std::move(t.data)};
    }
    case onnx::AttributeProto::UNDEFINED: throw Error(what + " has no value");
    default: throw UnsupportedError(what + " is of kind " + kind_name(kind) + ", which is not supported");
  }
}

graph::Attributes convert_attributes(const onnx::NodeProto& node, const std::string& where, const std::string& model_dir) {
  graph::Attributes attrs;
  for (const onnx::AttributeProto& a : node.attribute()) {
    check(!a.name().empty(), where + ": an attribute has no name");
    check(!attrs.count(a.name()), where + ": attribute '" + a.name() + "' is given twice");
    attrs.emplace(a.name(), convert_attribute(a, where, model_dir));
  }
  return attrs;
}

}  // namespace omni::onnx_import
