// Reference kernels for variadic elementwise ops with numpy broadcasting: Sum, Mean
// (float32), Min, Max (float32, float16, bfloat16, int64, int32, int8, uint8). The output
// starts as input 0 broadcast to the output shape, then folds in inputs 1..N-1 in order:
// y = op(y, x_k).
#include <array>
#include <cmath>
#include <type_traits>
#include <vector>

#include "omni/error.h"
#include "omni/kernels/broadcast.h"
#include "omni/kernels/half.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct VariadicState;
using VariadicLoop = void (*)(const VariadicState&, const RunContext&);

struct VariadicState : KernelState {
  std::vector<Broadcast<1>> inputs;  // input k onto the output shape
  VariadicLoop loop = nullptr;
};

struct AddOp {
  float operator()(float a, float b) const { return a + b; }
};
// ONNX's reference is numpy.minimum/maximum: a NaN on either side gives NaN. These are
// numpy's own formulas, so which NaN (and which zero of min(0, -0)) comes out matches too.
struct MinOp {
  template <typename T> T operator()(T a, T b) const {
    if constexpr (std::is_floating_point_v<T>) return (std::isnan(a) || a < b) ? a : b;
    else return a < b ? a : b;
  }
};
struct MaxOp {
  template <typename T> T operator()(T a, T b) const {
    if constexpr (std::is_floating_point_v<T>) return (std::isnan(a) || a > b) ? a : b;
    else return a > b ? a : b;
  }
};

// Op on a 16-bit float storage type H, computed in float. Min and Max return one of their
// operands, so converting back is exact (a signaling NaN comes back quiet).
template <typename H, typename Op>
struct InFloat {
  H operator()(H a, H b) const { return H::from_float(Op{}(a.to_float(), b.to_float())); }
};

template <typename T, typename Op, bool kDivideByCount = false>
void variadic_loop(const VariadicState& state, const RunContext& ctx) {
  T* y = ctx.outputs[0].as<T>();
  const T* first = ctx.inputs[0].as<const T>();
  state.inputs[0].run([&](int64_t i, const std::array<int64_t, 1>& in) { y[i] = first[in[0]]; });
  for (size_t k = 1; k < state.inputs.size(); ++k) {
    const T* x = ctx.inputs[k].as<const T>();
    state.inputs[k].run([&](int64_t i, const std::array<int64_t, 1>& in) { y[i] = Op{}(y[i], x[in[0]]); });
  }
  if constexpr (kDivideByCount) {
    const T count = static_cast<T>(state.inputs.size());
    for (int64_t i = 0; i < ctx.outputs[0].numel; ++i) y[i] /= count;
  }
}

void run_variadic(const RunContext& ctx) {
  const auto& state = ctx.state_as<VariadicState>();
  state.loop(state, ctx);
}

std::unique_ptr<VariadicState> make_state(const PrepareContext& ctx) {
  auto state = std::make_unique<VariadicState>();
  for (size_t k = 0; k < ctx.num_inputs(); ++k) state->inputs.emplace_back(std::array{ctx.input(k).shape}, ctx.output(0).shape);
  return state;
}

// Shape inference admits only the dtypes handled below; this guards a kernel called directly.
[[noreturn]] void reject_dtype(const PrepareContext& ctx) {
  throw Error(ctx.node().label() + ": no reference kernel for dtype " + std::string(dtype_name(ctx.input(0).dtype)));
}

template <bool kMean>
std::unique_ptr<KernelState> prepare_sum_or_mean(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  if (ctx.input(0).dtype != DType::kFloat32) reject_dtype(ctx);
  state->loop = variadic_loop<float, AddOp, kMean>;
  return state;
}

template <typename Op>
std::unique_ptr<KernelState> prepare_min_or_max(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  switch (ctx.input(0).dtype) {
    case DType::kFloat32: state->loop = variadic_loop<float, Op>; break;
    case DType::kInt64: state->loop = variadic_loop<int64_t, Op>; break;
    case DType::kInt32: state->loop = variadic_loop<int32_t, Op>; break;
    case DType::kInt8: state->loop = variadic_loop<int8_t, Op>; break;
    case DType::kUInt8: state->loop = variadic_loop<uint8_t, Op>; break;
    case DType::kFloat16: state->loop = variadic_loop<Float16, InFloat<Float16, Op>>; break;
    case DType::kBFloat16: state->loop = variadic_loop<BFloat16, InFloat<BFloat16, Op>>; break;
    default: reject_dtype(ctx);
  }
  return state;
}

}  // namespace

OMNI_REGISTER_KERNEL(sum_ref, {.op = "Sum", .name = "ref", .prepare = prepare_sum_or_mean<false>, .run = run_variadic});
OMNI_REGISTER_KERNEL(mean_ref, {.op = "Mean", .name = "ref", .prepare = prepare_sum_or_mean<true>, .run = run_variadic});
OMNI_REGISTER_KERNEL(min_ref, {.op = "Min", .name = "ref", .prepare = prepare_min_or_max<MinOp>, .run = run_variadic});
OMNI_REGISTER_KERNEL(max_ref, {.op = "Max", .name = "ref", .prepare = prepare_min_or_max<MaxOp>, .run = run_variadic});

}  // namespace omni::kernels
