// Constant: one tensor from exactly one of its value attributes. ConstantOfShape: a tensor of
// the constant `shape` input, every element the one-element `value` (default float32 0).
#include <variant>

#include "omni/error.h"
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

// A tensor attribute's bytes must fit its dtype and shape (it may come from an untrusted file).
void require_consistent(const InferContext& ctx, const TensorAttr& t, const char* what) {
  size_t expected = 0;
  try {
    expected = byte_size(t.shape, t.dtype);
  } catch (const Error& e) {
    ctx.require(false, std::string(what) + ": " + e.what());
  }
  ctx.require(t.data.size() == expected, std::string(what) + " holds " + std::to_string(t.data.size()) + " bytes, " +
                                             std::string(dtype_name(t.dtype)) + to_string(t.shape) + " needs " +
                                             std::to_string(expected));
}

void infer_constant(InferContext& ctx) {
  const Node& node = ctx.node();
  int given = 0;
  for (const char* name : {"value", "value_float", "value_floats", "value_int", "value_ints"})
    given += node.find_attr(name) != nullptr;
  ctx.require(given == 1, "needs exactly one of value, value_float, value_floats, value_int, value_ints; got " +
                              std::to_string(given));
  if (const AttrValue* v = node.find_attr("value")) {
    const auto& t = std::get<TensorAttr>(*v);
    require_consistent(ctx, t, "value");
    ctx.set_output(0, t.dtype, t.shape);
  } else if (node.find_attr("value_float")) {
    ctx.set_output(0, DType::kFloat32, {});
  } else if (node.find_attr("value_floats")) {
    ctx.set_output(0, DType::kFloat32, {static_cast<int64_t>(node.attr_floats("value_floats").size())});
  } else if (node.find_attr("value_int")) {
    ctx.set_output(0, DType::kInt64, {});
  } else {
    ctx.set_output(0, DType::kInt64, {static_cast<int64_t>(node.attr_ints("value_ints").size())});
  }
}

void infer_constant_of_shape(InferContext& ctx) {
  ctx.require_dtype(0, {DType::kInt64});
  ctx.require(ctx.input_shape(0).size() == 1, "shape must be a 1-D tensor, got shape " + to_string(ctx.input_shape(0)));
  const std::vector<int64_t> shape = ctx.constant_ints(0);
  for (int64_t d : shape) ctx.require(d >= 0, "shape " + to_string(shape) + " has a negative dim");
  DType dtype = DType::kFloat32;
  if (const AttrValue* v = ctx.node().find_attr("value")) {
    const auto& t = std::get<TensorAttr>(*v);
    require_consistent(ctx, t, "value");
    ctx.require(t.data.size() == dtype_size(t.dtype),
                "value must hold one element, its shape is " + to_string(t.shape));
    dtype = t.dtype;
  }
  try {
    ctx.set_output(0, dtype, shape);
  } catch (const Error& e) {
    ctx.require(false, e.what());
  }
}

}  // namespace

OMNI_REGISTER_OP(constant, {.op = "Constant",
                            .min_inputs = 0,
                            .max_inputs = 0,
                            .attrs = {{"value", AttrType::kTensor},
                                      {"value_float", AttrType::kFloat},
                                      {"value_floats", AttrType::kFloats},
                                      {"value_int", AttrType::kInt},
                                      {"value_ints", AttrType::kInts}},
                            .infer = infer_constant});
OMNI_REGISTER_OP(constant_of_shape,
                 {.op = "ConstantOfShape", .attrs = {{"value", AttrType::kTensor}}, .infer = infer_constant_of_shape});

}  // namespace omni::graph
