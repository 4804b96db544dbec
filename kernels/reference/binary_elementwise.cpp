// Reference kernels for binary elementwise ops with numpy broadcasting. Add/Sub/Mul/Div on
// float32, int64, int32; Pow with a float32 base; Equal (bool output) on float32, int64,
// int32, bool. Integer arithmetic is defined for every input (see the ops below).
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <type_traits>

#include "omni/error.h"
#include "omni/kernels/broadcast.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct BinaryState;
using BinaryLoop = void (*)(const BinaryState&, const RunContext&);

struct BinaryState : KernelState {
  Broadcast<2> broadcast;
  BinaryLoop loop = nullptr;  // the op on the node's dtypes, chosen at prepare
};

// A (input 0), B (input 1), Y (output) are storage types; bool is stored as uint8_t.
template <typename A, typename B, typename Y, typename Op>
void binary_loop(const BinaryState& state, const RunContext& ctx) {
  const A* a = ctx.inputs[0].as<const A>();
  const B* b = ctx.inputs[1].as<const B>();
  Y* y = ctx.outputs[0].as<Y>();
  state.broadcast.run([&](int64_t i, const std::array<int64_t, 2>& in) { y[i] = Op{}(a[in[0]], b[in[1]]); });
}

void run_binary(const RunContext& ctx) {
  const auto& state = ctx.state_as<BinaryState>();
  state.loop(state, ctx);
}

// Signed integers add, subtract and multiply in two's complement (wrapping, as the hardware
// does) instead of overflowing into undefined behaviour: the arithmetic is done unsigned.
// Only for int32/int64, whose unsigned types are not promoted to int.
template <typename T, typename Arithmetic>
T wrapping(T a, T b, Arithmetic arithmetic) {
  if constexpr (std::is_integral_v<T>) {
    static_assert(sizeof(T) >= sizeof(int));
    using U = std::make_unsigned_t<T>;
    return static_cast<T>(arithmetic(static_cast<U>(a), static_cast<U>(b)));
  } else {
    return arithmetic(a, b);
  }
}

struct AddOp {
  template <typename T> T operator()(T a, T b) const { return wrapping(a, b, std::plus<>{}); }
};
struct SubOp {
  template <typename T> T operator()(T a, T b) const { return wrapping(a, b, std::minus<>{}); }
};
struct MulOp {
  template <typename T> T operator()(T a, T b) const { return wrapping(a, b, std::multiplies<>{}); }
};
// Integer division truncates toward zero (C++, and ONNX's reference: true division, then
// astype). ONNX leaves x / 0 undefined for integers; we define it as 0. INT_MIN / -1 wraps
// to INT_MIN rather than trapping.
struct DivOp {
  template <typename T> T operator()(T a, T b) const {
    if constexpr (std::is_integral_v<T>) {
      if (b == 0) return 0;
      if (b == -1) return wrapping(T{0}, a, std::minus<>{});
      return a / b;
    } else {
      return a / b;
    }
  }
};
// In double, then rounded once to float (what numpy does for a float32 base and an integer
// exponent); an out-of-range result becomes +-inf under IEEE 754.
static_assert(std::numeric_limits<float>::is_iec559);
struct PowOp {
  template <typename E> float operator()(float base, E exponent) const {
    return static_cast<float>(std::pow(static_cast<double>(base), static_cast<double>(exponent)));
  }
};
struct EqualOp {
  template <typename T> uint8_t operator()(T a, T b) const { return a == b ? 1 : 0; }
};
// A bool byte other than 0 or 1 (an untrusted file) still means true.
struct EqualBoolOp {
  uint8_t operator()(uint8_t a, uint8_t b) const { return (a != 0) == (b != 0) ? 1 : 0; }
};

std::unique_ptr<BinaryState> make_state(const PrepareContext& ctx) {
  auto state = std::make_unique<BinaryState>();
  state->broadcast = Broadcast<2>({ctx.input(0).shape, ctx.input(1).shape}, ctx.output(0).shape);
  return state;
}

// Shape inference admits only the dtypes handled below; this guards a kernel called directly.
[[noreturn]] void reject_dtype(const PrepareContext& ctx, size_t input) {
  throw Error(ctx.node().label() + ": no reference kernel for input " + std::to_string(input) + " of dtype " +
              std::string(dtype_name(ctx.input(input).dtype)));
}

// Add, Sub, Mul, Div: one dtype in and out.
template <typename Op>
std::unique_ptr<KernelState> prepare_arithmetic(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  switch (ctx.input(0).dtype) {
    case DType::kFloat32: state->loop = binary_loop<float, float, float, Op>; break;
    case DType::kInt64: state->loop = binary_loop<int64_t, int64_t, int64_t, Op>; break;
    case DType::kInt32: state->loop = binary_loop<int32_t, int32_t, int32_t, Op>; break;
    default: reject_dtype(ctx, 0);
  }
  return state;
}

std::unique_ptr<KernelState> prepare_pow(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  if (ctx.input(0).dtype != DType::kFloat32) reject_dtype(ctx, 0);
  switch (ctx.input(1).dtype) {
    case DType::kFloat32: state->loop = binary_loop<float, float, float, PowOp>; break;
    case DType::kInt64: state->loop = binary_loop<float, int64_t, float, PowOp>; break;
    case DType::kInt32: state->loop = binary_loop<float, int32_t, float, PowOp>; break;
    default: reject_dtype(ctx, 1);
  }
  return state;
}

std::unique_ptr<KernelState> prepare_equal(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  switch (ctx.input(0).dtype) {
    case DType::kFloat32: state->loop = binary_loop<float, float, uint8_t, EqualOp>; break;
    case DType::kInt64: state->loop = binary_loop<int64_t, int64_t, uint8_t, EqualOp>; break;
    case DType::kInt32: state->loop = binary_loop<int32_t, int32_t, uint8_t, EqualOp>; break;
    case DType::kBool: state->loop = binary_loop<uint8_t, uint8_t, uint8_t, EqualBoolOp>; break;
    default: reject_dtype(ctx, 0);
  }
  return state;
}

}  // namespace

OMNI_REGISTER_KERNEL(add_ref, {.op = "Add", .name = "ref", .prepare = prepare_arithmetic<AddOp>, .run = run_binary});
OMNI_REGISTER_KERNEL(sub_ref, {.op = "Sub", .name = "ref", .prepare = prepare_arithmetic<SubOp>, .run = run_binary});
OMNI_REGISTER_KERNEL(mul_ref, {.op = "Mul", .name = "ref", .prepare = prepare_arithmetic<MulOp>, .run = run_binary});
OMNI_REGISTER_KERNEL(div_ref, {.op = "Div", .name = "ref", .prepare = prepare_arithmetic<DivOp>, .run = run_binary});
OMNI_REGISTER_KERNEL(pow_ref, {.op = "Pow", .name = "ref", .prepare = prepare_pow, .run = run_binary});
OMNI_REGISTER_KERNEL(equal_ref, {.op = "Equal", .name = "ref", .prepare = prepare_equal, .run = run_binary});

}  // namespace omni::kernels
