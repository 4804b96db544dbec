#include "omni/onnx_import/optimize.h"

namespace omni::onnx_import {

std::vector<std::string> optimize(graph::Graph& /*graph*/) { return {}; }

}  // namespace omni::onnx_import
