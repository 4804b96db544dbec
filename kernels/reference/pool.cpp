// Reference pooling kernels: MaxPool (float32, int64, int32, int8, uint8; with the optional
// Indices output), AveragePool, GlobalMaxPool, GlobalAveragePool (float32). All walk 3-D
// windows (lower ranks get unit axes; the global pools are one window over the flattened
// spatial dims). Window sums are accumulated in double.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "omni/graph/spatial.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

using graph::WindowAxis;

constexpr size_t kRank = 3;  // depth, height, width

enum class PoolKind { kMax, kAverage };

struct PoolState : KernelState {
  RunFn loop = nullptr;  // the pool on the node's dtype, chosen at prepare
  bool count_include_pad = false;
  bool column_major_indices = false;  // MaxPool's storage_order = 1
  int64_t planes = 0;                 // N * C
  std::array<WindowAxis, kRank> axes;

  int64_t plane_size() const { return axes[0].input * axes[1].input * axes[2].input; }
};

// Calls output(plane, od, oh, ow, y_index) for every output element, in row-major order.
template <typename Output>
void for_each_output(const PoolState& s, Output&& output) {
  const WindowAxis& ad = s.axes[0];
  const WindowAxis& ah = s.axes[1];
  const WindowAxis& aw = s.axes[2];
  int64_t y_index = 0;
  for (int64_t plane = 0; plane < s.planes; ++plane)
    for (int64_t od = 0; od < ad.output; ++od)
      for (int64_t oh = 0; oh < ah.output; ++oh)
        for (int64_t ow = 0; ow < aw.output; ++ow) output(plane, od, oh, ow, y_index++);
}

// Calls tap(id, ih, iw) for every tap of output window (od, oh, ow) that reads the input, in
// row-major order; returns the number of taps in the padded input (count_include_pad's divisor).
template <typename Tap>
int64_t for_each_tap(const PoolState& s, int64_t od, int64_t oh, int64_t ow, Tap&& tap) {
  const WindowAxis& ad = s.axes[0];
  const WindowAxis& ah = s.axes[1];
  const WindowAxis& aw = s.axes[2];
  auto inside = [](const WindowAxis& a, int64_t p) { return p >= 0 && p < a.input; };
  int64_t taps_in_padded_input = 0;
  for (int64_t kd = 0; kd < ad.kernel; ++kd) {
    const int64_t id = ad.window_start(od) + kd * ad.dilation;
    if (!ad.in_padded_input(id)) continue;
    for (int64_t kh = 0; kh < ah.kernel; ++kh) {
      const int64_t ih = ah.window_start(oh) + kh * ah.dilation;
      if (!ah.in_padded_input(ih)) continue;
      for (int64_t kw = 0; kw < aw.kernel; ++kw) {
        const int64_t iw = aw.window_start(ow) + kw * aw.dilation;
        if (!aw.in_padded_input(iw)) continue;
        ++taps_in_padded_input;
        if (inside(ad, id) && inside(ah, ih) && inside(aw, iw)) tap(id, ih, iw);
      }
    }
  }
  return taps_in_padded_input;
}

// Whether v beats the current max: larger, or the first NaN (NaN propagates, as numpy's max).
template <typename T>
bool beats(T v, T best) {
  if constexpr (std::is_floating_point_v<T>) return v > best || (std::isnan(v) && !std::isnan(best));
  else return v > best;
}

// Y = the window max (the first one in row-major order on ties); Indices = its position in
// the flattened X, ONNX's formula: plane * plane_size + the spatial offset, row-major
// (storage_order 0) or column-major (1, the first spatial dim fastest). A window over
// padding only gives the type's lowest value (-inf for float) and index -1.
template <typename T>
void run_max_pool(const RunContext& ctx) {
  using Limits = std::numeric_limits<T>;
  const auto& s = ctx.state_as<PoolState>();
  const T* x = ctx.inputs[0].as<const T>();
  T* y = ctx.outputs[0].as<T>();
  int64_t* indices = ctx.outputs.size() > 1 ? ctx.outputs[1].as<int64_t>() : nullptr;
  const int64_t depth = s.axes[0].input, height = s.axes[1].input, width = s.axes[2].input;
  for_each_output(s, [&](int64_t plane, int64_t od, int64_t oh, int64_t ow, int64_t y_index) {
    const T* x_plane = x + plane * s.plane_size();
    T best = Limits::has_infinity ? -Limits::infinity() : Limits::lowest();
    bool found = false;
    std::array<int64_t, kRank> at{};
    for_each_tap(s, od, oh, ow, [&](int64_t id, int64_t ih, int64_t iw) {
      const T v = x_plane[(id * height + ih) * width + iw];
      if (found && !beats(v, best)) return;
      best = v;
      found = true;
      at = {id, ih, iw};
    });
    y[y_index] = best;
    if (!indices) return;
    const int64_t offset = s.column_major_indices ? (at[2] * height + at[1]) * depth + at[0]
                                                  : (at[0] * height + at[1]) * width + at[2];
    indices[y_index] = found ? plane * s.plane_size() + offset : -1;
  });
}

void run_average_pool(const RunContext& ctx) {
  const auto& s = ctx.state_as<PoolState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t height = s.axes[1].input, width = s.axes[2].input;
  for_each_output(s, [&](int64_t plane, int64_t od, int64_t oh, int64_t ow, int64_t y_index) {
    const float* x_plane = x + plane * s.plane_size();
    double sum = 0.0;
    int64_t taps_in_input = 0;
    const int64_t taps_in_padded_input = for_each_tap(s, od, oh, ow, [&](int64_t id, int64_t ih, int64_t iw) {
      sum += x_plane[(id * height + ih) * width + iw];
      ++taps_in_input;
    });
    const int64_t count = s.count_include_pad ? taps_in_padded_input : taps_in_input;
    y[y_index] = count ? static_cast<float>(sum / static_cast<double>(count)) : 0.0f;
  });
}

RunFn pool_loop(const PrepareContext& ctx, PoolKind kind) {
  const DType dtype = ctx.input(0).dtype;
  if (kind == PoolKind::kAverage && dtype == DType::kFloat32) return run_average_pool;
  if (kind == PoolKind::kMax) {
    switch (dtype) {
      case DType::kFloat32: return run_max_pool<float>;
      case DType::kInt64: return run_max_pool<int64_t>;
      case DType::kInt32: return run_max_pool<int32_t>;
      case DType::kInt8: return run_max_pool<int8_t>;
      case DType::kUInt8: return run_max_pool<uint8_t>;
      default: break;
    }
  }
  ctx.require(false, "no reference pooling kernel for dtype " + std::string(dtype_name(dtype)));
  return nullptr;
}

std::unique_ptr<KernelState> make_pool_state(const PrepareContext& ctx, PoolKind kind, std::vector<WindowAxis> axes) {
  auto s = std::make_unique<PoolState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->loop = pool_loop(ctx, kind);
  s->count_include_pad = ctx.node().attr_int("count_include_pad", 0) != 0;
  s->column_major_indices = ctx.node().attr_int("storage_order", 0) == 1;
  s->planes = x[0] * x[1];
  axes = graph::pad_window_rank(std::move(axes), kRank);
  std::copy(axes.begin(), axes.end(), s->axes.begin());
  return s;
}

template <PoolKind kKind>
std::unique_ptr<KernelState> prepare_window_pool(const PrepareContext& ctx) {
  const graph::Shape& x = ctx.input(0).shape;
  ctx.require(x.size() - 2 <= kRank,
              "the reference pooling supports 1 to 3 spatial dims, got X " + graph::to_string(x));
  return make_pool_state(
      ctx, kKind,
      graph::window_geometry(ctx.node(), graph::Shape(x.begin() + 2, x.end()), ctx.node().attr_ints("kernel_shape")));
}

template <PoolKind kKind>
std::unique_ptr<KernelState> prepare_global_pool(const PrepareContext& ctx) {
  const graph::Shape& x = ctx.input(0).shape;
  WindowAxis all;  // one window over the spatial dims, flattened
  all.input = all.kernel = graph::numel(graph::Shape(x.begin() + 2, x.end()));
  return make_pool_state(ctx, kKind, {all});
}

void run_pool(const RunContext& ctx) { ctx.state_as<PoolState>().loop(ctx); }

}  // namespace

OMNI_REGISTER_KERNEL(max_pool_ref,
                     {.op = "MaxPool", .name = "ref", .prepare = prepare_window_pool<PoolKind::kMax>, .run = run_pool});
OMNI_REGISTER_KERNEL(average_pool_ref, {.op = "AveragePool",
                                        .name = "ref",
                                        .prepare = prepare_window_pool<PoolKind::kAverage>,
                                        .run = run_pool});
OMNI_REGISTER_KERNEL(global_max_pool_ref, {.op = "GlobalMaxPool",
                                           .name = "ref",
                                           .prepare = prepare_global_pool<PoolKind::kMax>,
                                           .run = run_pool});
OMNI_REGISTER_KERNEL(global_average_pool_ref, {.op = "GlobalAveragePool",
                                               .name = "ref",
                                               .prepare = prepare_global_pool<PoolKind::kAverage>,
                                               .run = run_pool});

}  // namespace omni::kernels
