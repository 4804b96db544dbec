// Reference Constant and ConstantOfShape: the bytes are known at prepare(); run() writes them.
#include <cstring>
#include <variant>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

template <typename T>
std::vector<std::byte> bytes_of(const T* values, size_t count) {
  const auto* first = reinterpret_cast<const std::byte*>(values);
  return std::vector<std::byte>(first, first + count * sizeof(T));
}

std::vector<std::byte> bytes_of(const graph::TensorAttr& t) { return bytes_of(t.data.data(), t.data.size()); }

struct ConstantState : KernelState {
  std::vector<std::byte> bytes;  // Constant: the whole output; ConstantOfShape: one element
};

// Shape inference has checked that exactly one value attribute is given and fits the output.
std::unique_ptr<KernelState> prepare_constant(const PrepareContext& ctx) {
  const graph::Node& node = ctx.node();
  auto state = std::make_unique<ConstantState>();
  if (const graph::AttrValue* v = node.find_attr("value")) {
    state->bytes = bytes_of(std::get<graph::TensorAttr>(*v));
  } else if (node.find_attr("value_float")) {
    const float f = node.attr_float("value_float", 0.0f);
    state->bytes = bytes_of(&f, 1);
  } else if (node.find_attr("value_floats")) {
    const std::vector<float> fs = node.attr_floats("value_floats");
    state->bytes = bytes_of(fs.data(), fs.size());
  } else if (node.find_attr("value_int")) {
    const int64_t i = node.attr_int("value_int", 0);
    state->bytes = bytes_of(&i, 1);
  } else {
    const std::vector<int64_t> is = node.attr_ints("value_ints");
    state->bytes = bytes_of(is.data(), is.size());
  }
  return state;
}

void run_constant(const RunContext& ctx) {
  const auto& bytes = ctx.state_as<ConstantState>().bytes;
  if (!bytes.empty()) std::memcpy(ctx.outputs[0].data, bytes.data(), bytes.size());
}

std::unique_ptr<KernelState> prepare_constant_of_shape(const PrepareContext& ctx) {
  auto state = std::make_unique<ConstantState>();
  if (const graph::AttrValue* v = ctx.node().find_attr("value")) {
    state->bytes = bytes_of(std::get<graph::TensorAttr>(*v));
  } else {
    const float zero = 0.0f;  // ONNX's default value
    state->bytes = bytes_of(&zero, 1);
  }
  return state;
}

void run_constant_of_shape(const RunContext& ctx) {
  const auto& element = ctx.state_as<ConstantState>().bytes;
  auto* out = static_cast<std::byte*>(ctx.outputs[0].data);
  for (int64_t i = 0; i < ctx.outputs[0].numel; ++i)
    std::memcpy(out + i * element.size(), element.data(), element.size());
}

}  // namespace

OMNI_REGISTER_KERNEL(constant_ref, {.op = "Constant", .name = "ref", .prepare = prepare_constant, .run = run_constant});
OMNI_REGISTER_KERNEL(constant_of_shape_ref, {.op = "ConstantOfShape",
                                             .name = "ref",
                                             .prepare = prepare_constant_of_shape,
                                             .run = run_constant_of_shape});

}  // namespace omni::kernels
