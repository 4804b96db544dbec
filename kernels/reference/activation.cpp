// Reference kernels for unary activations and elementwise math: float32 loops, plus Neg on
// int64/int32 and Clip on int64/int32/int8/uint8. NaN inputs give NaN outputs (every formula
// below keeps them).
#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

// An op's scalar parameters, read once at prepare from attributes or constant inputs.
struct ActivationParams : KernelState {
  float alpha = 0.0f;
  float beta = 0.0f;
};

using ActivationFn = float (*)(float, const ActivationParams&);

template <ActivationFn F>
void run_activation(const RunContext& ctx) {
  const auto& params = ctx.state_as<ActivationParams>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t n = ctx.outputs[0].numel;
  for (int64_t i = 0; i < n; ++i) y[i] = F(x[i], params);
}

std::unique_ptr<KernelState> prepare_no_params(const PrepareContext&) { return std::make_unique<ActivationParams>(); }

// Defaults repeat the schema's (graph/ops/activation.cpp): an absent attribute takes them.
std::unique_ptr<KernelState> prepare_leaky_relu(const PrepareContext& ctx) {
  auto params = std::make_unique<ActivationParams>();
  params->alpha = ctx.node().attr_float("alpha", 0.01f);
  return params;
}

std::unique_ptr<KernelState> prepare_hard_sigmoid(const PrepareContext& ctx) {
  auto params = std::make_unique<ActivationParams>();
  params->alpha = ctx.node().attr_float("alpha", 0.2f);
  params->beta = ctx.node().attr_float("beta", 0.5f);
  return params;
}

// Clip's bounds, in X's type: constant scalars read once here. An absent bound is the type's
// extreme (-inf / +inf for float), so one clamp serves every case.
struct ClipState : KernelState {
  RunFn loop = nullptr;
};
template <typename T>
struct ClipBounds : ClipState {
  T min{};
  T max{};
};

// Lower bound first, then upper: with min > max every element becomes max (ONNX, numpy.clip);
// a NaN x fails both comparisons and stays NaN.
template <typename T>
void clip_loop(const RunContext& ctx) {
  const auto& bounds = ctx.state_as<ClipBounds<T>>();
  const T* x = ctx.inputs[0].as<const T>();
  T* y = ctx.outputs[0].as<T>();
  const int64_t n = ctx.outputs[0].numel;
  for (int64_t i = 0; i < n; ++i) {
    const T at_least_min = x[i] < bounds.min ? bounds.min : x[i];
    y[i] = at_least_min > bounds.max ? bounds.max : at_least_min;
  }
}

template <typename T>
std::unique_ptr<KernelState> prepare_clip_of(const PrepareContext& ctx) {
  using Limits = std::numeric_limits<T>;
  auto bound = [&](size_t i, T absent) {
    if (!ctx.has_input(i)) return absent;
    const graph::Value& v = ctx.input(i);
    ctx.require(v.is_constant() && v.dtype == ctx.input(0).dtype && graph::numel(v.shape) == 1,
                "Clip's " + std::string(i == 1 ? "min" : "max") + " must be a constant scalar of X's dtype");
    return v.constant->as<T>()[0];
  };
  auto bounds = std::make_unique<ClipBounds<T>>();
  bounds->loop = clip_loop<T>;
  bounds->min = bound(1, Limits::has_infinity ? -Limits::infinity() : Limits::lowest());
  bounds->max = bound(2, Limits::has_infinity ? Limits::infinity() : Limits::max());
  return bounds;
}

std::unique_ptr<KernelState> prepare_clip(const PrepareContext& ctx) {
  switch (ctx.input(0).dtype) {
    case DType::kFloat32: return prepare_clip_of<float>(ctx);
    case DType::kInt64: return prepare_clip_of<int64_t>(ctx);
    case DType::kInt32: return prepare_clip_of<int32_t>(ctx);
    case DType::kInt8: return prepare_clip_of<int8_t>(ctx);
    case DType::kUInt8: return prepare_clip_of<uint8_t>(ctx);
    default:
      ctx.require(false, "no reference kernel for Clip on " + std::string(dtype_name(ctx.input(0).dtype)));
      return nullptr;
  }
}

void run_clip(const RunContext& ctx) { ctx.state_as<ClipState>().loop(ctx); }

// max(v, 0) then min(., 1), in this argument order, so that a NaN v stays NaN.
float clamp_unit(float v) { return std::min(std::max(v, 0.0f), 1.0f); }

float relu(float x, const ActivationParams&) { return std::max(x, 0.0f); }
float leaky_relu(float x, const ActivationParams& p) { return x < 0.0f ? p.alpha * x : x; }
float sigmoid(float x, const ActivationParams&) { return 1.0f / (1.0f + std::exp(-x)); }
float hard_sigmoid(float x, const ActivationParams& p) { return clamp_unit(p.alpha * x + p.beta); }
float hard_swish(float x, const ActivationParams&) { return x * clamp_unit(x * (1.0f / 6.0f) + 0.5f); }
float float_tanh(float x, const ActivationParams&) { return std::tanh(x); }
float float_erf(float x, const ActivationParams&) { return std::erf(x); }
float float_exp(float x, const ActivationParams&) { return std::exp(x); }
float reciprocal(float x, const ActivationParams&) { return 1.0f / x; }
float float_sqrt(float x, const ActivationParams&) { return std::sqrt(x); }

template <typename T>
void negate(const RunContext& ctx) {
  const T* x = ctx.inputs[0].as<const T>();
  T* y = ctx.outputs[0].as<T>();
  const int64_t n = ctx.outputs[0].numel;
  for (int64_t i = 0; i < n; ++i) {
    if constexpr (std::is_integral_v<T>) {
      // Two's-complement wrap (-INT_MIN == INT_MIN) instead of signed-overflow UB.
      using U = std::make_unsigned_t<T>;
      y[i] = static_cast<T>(U{0} - static_cast<U>(x[i]));
    } else {
      y[i] = -x[i];
    }
  }
}

void run_neg(const RunContext& ctx) {
  switch (ctx.inputs[0].dtype) {
    case DType::kInt64: return negate<int64_t>(ctx);
    case DType::kInt32: return negate<int32_t>(ctx);
    default: return negate<float>(ctx);  // shape inference admits only float32 besides
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(relu_ref, {.op = "Relu", .name = "ref", .prepare = prepare_no_params, .run = run_activation<relu>});
OMNI_REGISTER_KERNEL(leaky_relu_ref,
                     {.op = "LeakyRelu", .name = "ref", .prepare = prepare_leaky_relu, .run = run_activation<leaky_relu>});
OMNI_REGISTER_KERNEL(sigmoid_ref, {.op = "Sigmoid", .name = "ref", .prepare = prepare_no_params, .run = run_activation<sigmoid>});
OMNI_REGISTER_KERNEL(hard_sigmoid_ref, {.op = "HardSigmoid", .name = "ref", .prepare = prepare_hard_sigmoid,
                                        .run = run_activation<hard_sigmoid>});
OMNI_REGISTER_KERNEL(hard_swish_ref,
                     {.op = "HardSwish", .name = "ref", .prepare = prepare_no_params, .run = run_activation<hard_swish>});
OMNI_REGISTER_KERNEL(tanh_ref, {.op = "Tanh", .name = "ref", .prepare = prepare_no_params, .run = run_activation<float_tanh>});
OMNI_REGISTER_KERNEL(erf_ref, {.op = "Erf", .name = "ref", .prepare = prepare_no_params, .run = run_activation<float_erf>});
OMNI_REGISTER_KERNEL(exp_ref, {.op = "Exp", .name = "ref", .prepare = prepare_no_params, .run = run_activation<float_exp>});
OMNI_REGISTER_KERNEL(neg_ref, {.op = "Neg", .name = "ref", .prepare = prepare_stateless, .run = run_neg});
OMNI_REGISTER_KERNEL(reciprocal_ref,
                     {.op = "Reciprocal", .name = "ref", .prepare = prepare_no_params, .run = run_activation<reciprocal>});
OMNI_REGISTER_KERNEL(sqrt_ref, {.op = "Sqrt", .name = "ref", .prepare = prepare_no_params, .run = run_activation<float_sqrt>});
OMNI_REGISTER_KERNEL(clip_ref, {.op = "Clip", .name = "ref", .prepare = prepare_clip, .run = run_clip});

}  // namespace omni::kernels
