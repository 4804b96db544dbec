// ONNX metadata_props -> graph::Metadata (see converters/onnx/README.md, "Metadata").
#pragma once

#include <onnx/onnx_pb.h>

#include "omni/graph/metadata.h"

namespace omni::onnx_import {

// Copies every metadata_props entry into `metadata`. Values stay strings, except the known
// keys of an OmniAdapt export (omniadapt_metadata_version "1"), which are parsed into typed
// values: JSON lists into vectors, counts into int64, epsilon/momentum into double. A key
// `metadata` already holds (the converter's own: producer, model_name, onnx_*) is stored as
// "onnx_metadata.<key>" instead. Throws omni::Error for an empty or repeated key, or a
// known key whose value does not parse.
void copy_metadata_props(const onnx::ModelProto& model, graph::Metadata& metadata);

}  // namespace omni::onnx_import
