// SIMD LayerNormalization, Softmax and BatchNormalization (inference) over the row functions
// of simd/norm.h. Tasks are rows (LayerNorm, Softmax) or (n, c) planes (BatchNorm), so each
// output is one fixed sequence of operations whatever the thread count.
// Declined (the reference takes them): LayerNorm whose Scale or B is neither one value nor
// the whole normalized size; Softmax along any axis but the last; BatchNorm's training mode.
#include "simd/norm.h"

#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"

namespace omni::kernels::simd {

#if defined(__x86_64__)
extern const NormOps norm_avx2, norm_avx512;
#elif defined(__aarch64__)
extern const NormOps norm_neon;
#endif

const NormOps* norm_ops(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
      return &norm_avx2;
    case Isa::kAvx512:
      return &norm_avx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
      return &norm_neon;
#endif
    default:
      return nullptr;
  }
}

namespace {

struct SimdNormState : KernelState {
  const NormOps* ops = nullptr;
  int64_t rows = 0, size = 0;  // rows of `size` (BatchNorm: planes of `size`, rows = N * C)
  int64_t channels = 1;        // BatchNorm
  float epsilon = 1e-5f;
  bool has_bias = false;
  bool scale_broadcast = false, bias_broadcast = false;
};

// One thread for less than this many elements.
constexpr int64_t kSmallWork = 32768;

template <class Body>
void for_each_row(const SimdNormState& s, const RunContext& ctx, Body&& body) {
  const int team = s.rows * s.size < kSmallWork ? 1 : ctx.threads;
  parallel_for(team, s.rows, body);
}

int64_t axis_of(const PrepareContext& ctx) {
  return graph::normalize_axis(ctx.node().attr_int("axis", -1), static_cast<int64_t>(ctx.input(0).shape.size()),
                               ctx.node().label());
}

bool float_inputs(const PrepareContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i) && ctx.input(i).dtype != DType::kFloat32) return false;
  }
  return true;
}

// --- LayerNormalization ---

template <Isa kIsa>
bool supports_layer_norm(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !norm_ops(kIsa) || !float_inputs(ctx)) return false;
  const graph::Shape& x = ctx.input(0).shape;
  const int64_t size = graph::numel(graph::Shape(x.begin() + axis_of(ctx), x.end()));
  auto fits = [&](size_t i) {
    const int64_t n = graph::numel(ctx.input(i).shape);
    return n == 1 || n == size;
  };
  return size > 0 && fits(1) && (!ctx.has_input(2) || fits(2));
}

template <Isa kIsa>
std::unique_ptr<KernelState> prepare_layer_norm(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdNormState>();
  const graph::Shape& x = ctx.input(0).shape;
  const int64_t axis = axis_of(ctx);
  s->ops = norm_ops(kIsa);
  s->rows = graph::numel(graph::Shape(x.begin(), x.begin() + axis));
  s->size = graph::numel(graph::Shape(x.begin() + axis, x.end()));
  s->epsilon = ctx.node().attr_float("epsilon", 1e-5f);
  s->scale_broadcast = graph::numel(ctx.input(1).shape) == 1 && s->size != 1;
  s->has_bias = ctx.has_input(2);
  s->bias_broadcast = s->has_bias && graph::numel(ctx.input(2).shape) == 1 && s->size != 1;
  return s;
}

void run_layer_norm(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdNormState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  float* mean = ctx.outputs.size() > 1 ? ctx.outputs[1].as<float>() : nullptr;
  float* inv_std = ctx.outputs.size() > 2 ? ctx.outputs[2].as<float>() : nullptr;
  const LayerNormRow row{.scale = ctx.inputs[1].as<const float>(),
                         .bias = s.has_bias ? ctx.inputs[2].as<const float>() : nullptr,
                         .scale_broadcast = s.scale_broadcast,
                         .bias_broadcast = s.bias_broadcast,
                         .epsilon = s.epsilon};
  for_each_row(s, ctx, [&](int64_t r) {
    float m = 0.0f, is = 0.0f;
    s.ops->layer_norm_row(row, x + r * s.size, y + r * s.size, s.size, &m, &is);
    if (mean) mean[r] = m;
    if (inv_std) inv_std[r] = is;
  });
}

// --- Softmax ---

template <Isa kIsa>
bool supports_softmax(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !norm_ops(kIsa) || !float_inputs(ctx)) return false;
  return axis_of(ctx) == static_cast<int64_t>(ctx.input(0).shape.size()) - 1;
}

template <Isa kIsa>
std::unique_ptr<KernelState> prepare_softmax(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdNormState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->ops = norm_ops(kIsa);
  s->size = x.back();
  s->rows = s->size ? graph::numel(x) / s->size : 0;
  return s;
}

void run_softmax(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdNormState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  for_each_row(s, ctx, [&](int64_t r) { s.ops->softmax_row(x + r * s.size, y + r * s.size, s.size); });
}

// --- BatchNormalization (inference) ---

template <Isa kIsa>
bool supports_batch_norm(const PrepareContext& ctx) {
  return ctx.isa() == kIsa && norm_ops(kIsa) && float_inputs(ctx) && ctx.num_outputs() == 1 &&
         ctx.node().attr_int("training_mode", 0) == 0;
}

template <Isa kIsa>
std::unique_ptr<KernelState> prepare_batch_norm(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdNormState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->ops = norm_ops(kIsa);
  s->channels = x.size() > 1 ? x[1] : 1;
  s->rows = x[0] * s->channels;
  s->size = graph::numel(graph::Shape(x.begin() + std::min<ptrdiff_t>(2, static_cast<ptrdiff_t>(x.size())), x.end()));
  s->epsilon = ctx.node().attr_float("epsilon", 1e-5f);
  return s;
}

void run_batch_norm(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdNormState>();
  const float* x = ctx.inputs[0].as<const float>();
  const float* scale = ctx.inputs[1].as<const float>();
  const float* bias = ctx.inputs[2].as<const float>();
  const float* mean = ctx.inputs[3].as<const float>();
  const float* var = ctx.inputs[4].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  for_each_row(s, ctx, [&](int64_t r) {
    const int64_t c = r % s.channels;
    const float gain = scale[c] / std::sqrt(var[c] + s.epsilon);  // as the reference
    s.ops->affine_row(x + r * s.size, y + r * s.size, s.size, mean[c], gain, bias[c]);
  });
}

constexpr int kSimdPriority = 10;

#define OMNI_SIMD_NORM_KERNEL(id, op_type, family, suffix, isa)                   \
  OMNI_REGISTER_KERNEL(id##_simd_##suffix, {.op = op_type,                        \
                                            .name = #family "_f32_simd_" #suffix, \
                                            .priority = kSimdPriority,            \
                                            .prepare = prepare_##family<isa>,     \
                                            .run = run_##family,                  \
                                            .supports = supports_##family<isa>})
#define OMNI_SIMD_NORM_KERNELS(suffix, isa)                                         \
  OMNI_SIMD_NORM_KERNEL(layer_norm, "LayerNormalization", layer_norm, suffix, isa); \
  OMNI_SIMD_NORM_KERNEL(softmax, "Softmax", softmax, suffix, isa);                  \
  OMNI_SIMD_NORM_KERNEL(batch_norm, "BatchNormalization", batch_norm, suffix, isa)

#if defined(__x86_64__)
OMNI_SIMD_NORM_KERNELS(avx2, Isa::kAvx2);
OMNI_SIMD_NORM_KERNELS(avx512, Isa::kAvx512);
#elif defined(__aarch64__)
OMNI_SIMD_NORM_KERNELS(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels::simd
