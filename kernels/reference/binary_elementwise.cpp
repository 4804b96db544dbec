// Reference kernels for binary elementwise ops with numpy broadcasting. Add/Sub/Mul/Div on
// float32, int64, int32, int8, uint8; Pow with a float32, int64 or int32 base and a float32,
// int64, int32, int8 or uint8 exponent; Equal (bool output) on float32, int64, int32, bool.
// Integer arithmetic is defined for every input (see the ops below).
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <type_traits>

#include "omni/error.h"
#include "omni/kernels/broadcast.h"
#include "omni/kernels/half.h"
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

// Integers add, subtract and multiply modulo 2^n (two's complement wrap, as numpy) instead of
// overflowing into undefined behaviour: 32/64-bit ones in their unsigned type; 8-bit ones in
// int, which holds every exact result, and the conversion back keeps the low 8 bits (defined
// since C++20). (16-bit types would promote their unsigned type to int and could overflow.)
template <typename T, typename Arithmetic>
T wrapping(T a, T b, Arithmetic arithmetic) {
  if constexpr (std::is_integral_v<T>) {
    static_assert(sizeof(T) == 1 || sizeof(T) >= sizeof(int));
    using Exact = std::conditional_t<sizeof(T) == 1, int, std::make_unsigned_t<T>>;
    return static_cast<T>(arithmetic(static_cast<Exact>(a), static_cast<Exact>(b)));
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
      if constexpr (std::is_signed_v<T>) {
        if (b == -1) return wrapping(T{0}, a, std::minus<>{});
      }
      return static_cast<T>(a / b);
    } else {
      return a / b;
    }
  }
};

// Pow, output of the base's type:
// - float base: in double, then rounded once to float (what numpy does for a float32 base and
//   an integer exponent); an out-of-range result becomes +-inf under IEEE 754.
// - integer base, integer exponent: repeated squaring with MulOp, so the result wraps modulo
//   2^n as numpy's integer power does. A negative exponent (numpy refuses it) gives
//   1 / base^|e| truncated toward zero: 1 for base 1, +-1 for base -1, else 0 (0^-e too,
//   like x / 0 = 0 above).
// - integer base, float exponent: in double, then to the base's type as Cast converts
//   (truncated toward zero; saturated at the type's range; NaN -> 0). ONNX's reference is
//   numpy's power then astype, which agrees wherever that is defined.
static_assert(std::numeric_limits<float>::is_iec559);
struct PowOp {
  template <typename B, typename E> B operator()(B base, E exponent) const {
    if constexpr (std::is_floating_point_v<B>) {
      return static_cast<B>(std::pow(static_cast<double>(base), static_cast<double>(exponent)));
    } else if constexpr (std::is_floating_point_v<E>) {
      return float_to_integer<B>(std::pow(static_cast<double>(base), static_cast<double>(exponent)));
    } else {
      if constexpr (std::is_signed_v<E>) {
        if (exponent < 0) return base == 1 ? 1 : base == -1 ? (exponent % 2 == 0 ? 1 : -1) : 0;
      }
      B result = 1;
      for (; exponent > 0; exponent /= 2) {
        if (exponent % 2 == 1) result = MulOp{}(result, base);
        base = MulOp{}(base, base);
      }
      return result;
    }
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
    case DType::kInt8: state->loop = binary_loop<int8_t, int8_t, int8_t, Op>; break;
    case DType::kUInt8: state->loop = binary_loop<uint8_t, uint8_t, uint8_t, Op>; break;
    default: reject_dtype(ctx, 0);
  }
  return state;
}

// Pow: the loop for base type B over the exponent's dtype.
template <typename B>
void set_pow_loop(const PrepareContext& ctx, BinaryState& state) {
  switch (ctx.input(1).dtype) {
    case DType::kFloat32: state.loop = binary_loop<B, float, B, PowOp>; break;
    case DType::kInt64: state.loop = binary_loop<B, int64_t, B, PowOp>; break;
    case DType::kInt32: state.loop = binary_loop<B, int32_t, B, PowOp>; break;
    case DType::kInt8: state.loop = binary_loop<B, int8_t, B, PowOp>; break;
    case DType::kUInt8: state.loop = binary_loop<B, uint8_t, B, PowOp>; break;
    default: reject_dtype(ctx, 1);
  }
}

std::unique_ptr<KernelState> prepare_pow(const PrepareContext& ctx) {
  auto state = make_state(ctx);
  switch (ctx.input(0).dtype) {
    case DType::kFloat32: set_pow_loop<float>(ctx, *state); break;
    case DType::kInt64: set_pow_loop<int64_t>(ctx, *state); break;
    case DType::kInt32: set_pow_loop<int32_t>(ctx, *state); break;
    default: reject_dtype(ctx, 0);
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
