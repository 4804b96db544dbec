// Reference kernel for Cast among float32, float16, bfloat16, int64, int32, uint8, int8 and
// bool. Every conversion is defined for every input value (ONNX opset 17 leaves some undefined):
//   float -> integer: truncates toward zero, like static_cast, but saturates values beyond
//                     the target's range (+-inf included) to its min/max, and NaN -> 0;
//   integer -> narrower integer: keeps the low bits (two's complement wrap, as numpy);
//   anything -> bool: nonzero -> true (NaN -> true, as numpy); bool -> number: 0 or 1;
//   integer -> float: rounds to nearest;
//   float16/bfloat16: go through float32 (omni/kernels/half.h): from them exactly, to them
//                     rounding to nearest even, Inf/NaN kept. So integer -> bfloat16 rounds
//                     twice (to float32, then to bfloat16), as ONNX's reference does.
#include <cstdint>
#include <type_traits>

#include "omni/error.h"
#include "omni/kernels/half.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

// bool's elements are stored as one byte each; any nonzero byte means true.
template <typename T>
using Stored = std::conditional_t<std::is_same_v<T, bool>, uint8_t, T>;

template <typename To, typename From>
To convert(From x) {
  if constexpr (std::is_same_v<To, From>) {
    return x;  // bit for bit (a float16 NaN keeps its payload)
  } else if constexpr (kIsHalfFloat<From>) {
    return convert<To>(x.to_float());
  } else if constexpr (kIsHalfFloat<To>) {
    return To::from_float(convert<float>(x));
  } else if constexpr (std::is_same_v<To, bool>) {
    return x != From{0};
  } else if constexpr (std::is_floating_point_v<From> && std::is_integral_v<To>) {
    return float_to_integer<To>(x);
  } else {
    return static_cast<To>(x);
  }
}

template <typename From, typename To>
void cast_loop(const RunContext& ctx) {
  const Stored<From>* x = ctx.inputs[0].as<const Stored<From>>();
  Stored<To>* y = ctx.outputs[0].as<Stored<To>>();
  const int64_t n = ctx.outputs[0].numel;
  for (int64_t i = 0; i < n; ++i) {
    From value;
    if constexpr (std::is_same_v<From, bool>) value = x[i] != 0;
    else value = x[i];
    y[i] = static_cast<Stored<To>>(convert<To>(value));
  }
}

using CastFn = void (*)(const RunContext&);

struct CastState : KernelState {
  CastFn cast = nullptr;
};

// Calls visit(T{}) with the C++ type of dtype; false for a dtype Cast does not handle.
template <typename Visit>
bool visit_cast_type(DType dtype, Visit&& visit) {
  switch (dtype) {
    case DType::kFloat32: visit(float{}); return true;
    case DType::kFloat16: visit(Float16{}); return true;
    case DType::kBFloat16: visit(BFloat16{}); return true;
    case DType::kInt64: visit(int64_t{}); return true;
    case DType::kInt32: visit(int32_t{}); return true;
    case DType::kUInt8: visit(uint8_t{}); return true;
    case DType::kInt8: visit(int8_t{}); return true;
    case DType::kBool: visit(bool{}); return true;
    default: return false;
  }
}

std::unique_ptr<KernelState> prepare_cast(const PrepareContext& ctx) {
  auto state = std::make_unique<CastState>();
  const DType from = ctx.input(0).dtype, to = ctx.output(0).dtype;
  const bool known = visit_cast_type(from, [&](auto from_value) {
    visit_cast_type(to, [&](auto to_value) { state->cast = cast_loop<decltype(from_value), decltype(to_value)>; });
  });
  ctx.require(known && state->cast != nullptr, "no reference kernel casts " + std::string(dtype_name(from)) + " to " +
                                                   std::string(dtype_name(to)));
  return state;
}

void run_cast(const RunContext& ctx) { ctx.state_as<CastState>().cast(ctx); }

}  // namespace

OMNI_REGISTER_KERNEL(cast_ref, {.op = "Cast", .name = "ref", .prepare = prepare_cast, .run = run_cast});

}  // namespace omni::kernels
