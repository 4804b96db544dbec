// Typed node attributes, with ONNX's kinds: int, float, string, their lists, and a tensor
// (Constant's `value`, ConstantOfShape's fill value).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "omni/dtype.h"
#include "omni/graph/shape.h"
#include "omni/graph/tensor_data.h"

namespace omni::graph {

struct TensorAttr {
  DType dtype = DType::kFloat32;
  Shape shape;
  TensorData data;
};

// The index of each alternative is its AttrType code.
using AttrValue = std::variant<int64_t, float, std::string, std::vector<int64_t>,
                               std::vector<float>, std::vector<std::string>, TensorAttr>;

// The numeric values are part of the model-file format: never renumber.
enum class AttrType : uint8_t { kInt = 0, kFloat, kString, kInts, kFloats, kStrings, kTensor };

constexpr std::string_view attr_type_name(AttrType t) {
  constexpr std::string_view names[] = {"int", "float", "string", "ints", "floats", "strings", "tensor"};
  return names[static_cast<size_t>(t)];
}

inline AttrType type_of(const AttrValue& v) { return static_cast<AttrType>(v.index()); }

using Attributes = std::map<std::string, AttrValue, std::less<>>;

}  // namespace omni::graph
