// Reference pooling kernels: MaxPool, AveragePool, GlobalMaxPool, GlobalAveragePool. All run
// one loop over 3-D windows (lower ranks get unit axes; the global pools are one window over
// the flattened spatial dims). Window sums are accumulated in double.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "omni/graph/spatial.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

using graph::WindowAxis;

constexpr size_t kRank = 3;  // depth, height, width

enum class PoolKind { kMax, kAverage };

struct PoolState : KernelState {
  PoolKind kind = PoolKind::kMax;
  bool count_include_pad = false;
  int64_t planes = 0;  // N * C
  std::array<WindowAxis, kRank> axes;
};

std::unique_ptr<KernelState> make_pool_state(const PrepareContext& ctx, PoolKind kind, std::vector<WindowAxis> axes) {
  auto s = std::make_unique<PoolState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->kind = kind;
  s->count_include_pad = ctx.node().attr_int("count_include_pad", 0) != 0;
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

// Max that propagates NaN (as numpy's max does), whichever operand holds it.
float max_with_nan(float a, float b) { return a > b || std::isnan(a) ? a : b; }

void run_pool(const RunContext& ctx) {
  const auto& s = ctx.state_as<PoolState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const WindowAxis& ad = s.axes[0];
  const WindowAxis& ah = s.axes[1];
  const WindowAxis& aw = s.axes[2];
  auto inside = [](const WindowAxis& a, int64_t p) { return p >= 0 && p < a.input; };

  for (int64_t plane = 0; plane < s.planes; ++plane) {
    const float* x_plane = x + plane * ad.input * ah.input * aw.input;
    for (int64_t od = 0; od < ad.output; ++od) {
      for (int64_t oh = 0; oh < ah.output; ++oh) {
        for (int64_t ow = 0; ow < aw.output; ++ow) {
          float max = -std::numeric_limits<float>::infinity();
          double sum = 0.0;
          int64_t taps_in_input = 0;
          int64_t taps_in_padded_input = 0;  // count_include_pad's divisor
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
                if (!inside(ad, id) || !inside(ah, ih) || !inside(aw, iw)) continue;
                const float v = x_plane[(id * ah.input + ih) * aw.input + iw];
                ++taps_in_input;
                max = max_with_nan(max, v);
                sum += v;
              }
            }
          }
          float& out = y[((plane * ad.output + od) * ah.output + oh) * aw.output + ow];
          if (s.kind == PoolKind::kMax) {
            out = max;  // -inf for a window over padding only
          } else {
            const int64_t count = s.count_include_pad ? taps_in_padded_input : taps_in_input;
            out = count ? static_cast<float>(sum / static_cast<double>(count)) : 0.0f;
          }
        }
      }
    }
  }
}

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
