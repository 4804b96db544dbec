// ONNX AttributeProto -> graph::AttrValue.
#pragma once

#include <string>

#include <onnx/onnx_pb.h>

#include "omni/graph/attribute.h"

namespace omni::onnx_import {

// `where` names the node in messages; `model_dir` is where a tensor attribute's external
// data may be read from (empty: refused). Graph, sparse-tensor and type attributes and
// references to function attributes throw UnsupportedError.
graph::AttrValue convert_attribute(const onnx::AttributeProto& attr, const std::string& where, const std::string& model_dir);

// All attributes of a node; an attribute given twice is an error.
graph::Attributes convert_attributes(const onnx::NodeProto& node, const std::string& where, const std::string& model_dir);

}  // namespace omni::onnx_import
