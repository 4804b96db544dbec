// Reference Conv: a direct loop over 1-D to 3-D windows (lower ranks run as 3-D with unit
// axes). Each output row is accumulated tap by tap over (input channel, kd, kh, kw), so every
// output element sums in one fixed order whatever the thread count; threads split the
// (batch, filter) planes, which keeps the result bitwise identical for any count.
//
// In int8 (kernels::int8_conv; quantize.h), the oracle of the int8 kernels: W quantized per
// filter at load, X's elements with 1 / input_scale, each output the exact int32 sum of their
// products over the taps inside the input, then fma(float(sum), output_scale[m], B[m])
// (float(sum) * output_scale[m] without B): the int8 kernels' epilogue order.
#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "omni/graph/spatial.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/quantize.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

using graph::WindowAxis;

constexpr size_t kRank = 3;  // depth, height, width

struct ConvState : KernelState {
  int64_t batch = 0, channels = 0, filters = 0, group = 1;
  bool has_bias = false;
  std::array<WindowAxis, kRank> axes;
  // Per width tap kw: the output columns whose input column is inside the input.
  std::vector<std::pair<int64_t, int64_t>> columns_reading_input;
  // int8: W quantized per filter (the columns of W^T [K, M]), int8_output_scales, 1 / input_scale.
  std::optional<Int8Columns> int8_w;
  std::vector<float> output_scales;
  float inv_input_scale = 1.0f;
};

std::unique_ptr<KernelState> prepare_conv(const PrepareContext& ctx) {
  const graph::Shape& x = ctx.input(0).shape;
  const graph::Shape& w = ctx.input(1).shape;
  ctx.require(x.size() >= 3 && x.size() - 2 <= kRank,
              "the reference Conv supports 1 to 3 spatial dims, got X " + graph::to_string(x));
  auto s = std::make_unique<ConvState>();
  s->batch = x[0];
  s->channels = x[1];
  s->filters = w[0];
  s->group = ctx.node().attr_int("group", 1);
  s->has_bias = ctx.has_input(2);
  const auto axes = graph::pad_window_rank(graph::window_geometry(ctx.node(), graph::Shape(x.begin() + 2, x.end()),
                                                                  std::vector<int64_t>(w.begin() + 2, w.end())),
                                           kRank);
  std::copy(axes.begin(), axes.end(), s->axes.begin());
  for (int64_t kw = 0; kw < s->axes[2].kernel; ++kw)
    s->columns_reading_input.push_back(s->axes[2].outputs_reading_input(kw));
  if (int8_conv(ctx)) {
    const float input_scale = ctx.node().attr_float("input_scale", 1.0f);
    const int64_t k = graph::numel(w) / s->filters;
    s->inv_input_scale = 1.0f / input_scale;
    s->int8_w = quantize_int8_columns(ctx.input(1).constant->as<float>(), 1, k, k, s->filters);
    s->output_scales = int8_output_scales(input_scale, s->int8_w->scales);
  }
  return s;
}

// row[o] += tap * in_row[o * stride + offset] for o in [first, end): the inner loop of Conv.
void accumulate_tap(float* __restrict row, const float* __restrict in_row, float tap, std::pair<int64_t, int64_t> range,
                    int64_t stride, int64_t offset) {
  const auto [first, end] = range;
  if (first >= end) return;
  if (stride == 1) {  // contiguous: lets the compiler vectorize; same arithmetic as below
    const float* src = in_row + first + offset;
    for (int64_t o = first; o < end; ++o) row[o] += tap * src[o - first];
  } else {
    for (int64_t o = first; o < end; ++o) row[o] += tap * in_row[o * stride + offset];
  }
}

// int8 (group 1): output plane `plane` (image n, filter m) one element at a time, its taps in
// (c, kd, kh, kw) order.
void run_int8_plane(const ConvState& s, const float* x, const float* bias, float* y, int64_t plane) {
  const WindowAxis& ad = s.axes[0];
  const WindowAxis& ah = s.axes[1];
  const WindowAxis& aw = s.axes[2];
  const int64_t in_plane = ad.input * ah.input * aw.input;
  const int64_t out_plane = ad.output * ah.output * aw.output;
  const int64_t n = plane / s.filters;
  const int64_t m = plane % s.filters;
  for (int64_t o = 0; o < out_plane; ++o) {
    const int64_t od = o / (ah.output * aw.output), oh = o / aw.output % ah.output, ow = o % aw.output;
    int32_t acc = 0;
    int64_t k = 0;  // (c, kd, kh, kw), W's order
    for (int64_t c = 0; c < s.channels; ++c) {
      for (int64_t kd = 0; kd < ad.kernel; ++kd) {
        for (int64_t kh = 0; kh < ah.kernel; ++kh) {
          for (int64_t kw = 0; kw < aw.kernel; ++kw, ++k) {
            const int64_t id = ad.window_start(od) + kd * ad.dilation;
            const int64_t ih = ah.window_start(oh) + kh * ah.dilation;
            const int64_t iw = aw.window_start(ow) + kw * aw.dilation;
            if (id < 0 || id >= ad.input || ih < 0 || ih >= ah.input || iw < 0 || iw >= aw.input) continue;
            const float v = x[(n * s.channels + c) * in_plane + (id * ah.input + ih) * aw.input + iw];
            acc += quantize_int8(v, s.inv_input_scale) * s.int8_w->at(k, m);
          }
        }
      }
    }
    const float scale = s.output_scales[static_cast<size_t>(m)];
    y[plane * out_plane + o] =
        bias ? std::fma(static_cast<float>(acc), scale, bias[m]) : static_cast<float>(acc) * scale;
  }
}

void run_conv(const RunContext& ctx) {
  const auto& s = ctx.state_as<ConvState>();
  const float* x = ctx.inputs[0].as<const float>();
  const float* w = ctx.inputs[1].as<const float>();
  const float* bias = s.has_bias ? ctx.inputs[2].as<const float>() : nullptr;
  float* y = ctx.outputs[0].as<float>();
  if (s.int8_w) {
    parallel_for(ctx.threads, s.batch * s.filters, [&](int64_t plane) { run_int8_plane(s, x, bias, y, plane); });
    return;
  }
  const WindowAxis& ad = s.axes[0];
  const WindowAxis& ah = s.axes[1];
  const WindowAxis& aw = s.axes[2];
  const int64_t in_plane = ad.input * ah.input * aw.input;
  const int64_t out_plane = ad.output * ah.output * aw.output;
  const int64_t taps = ad.kernel * ah.kernel * aw.kernel;
  const int64_t group_channels = s.channels / s.group;
  const int64_t group_filters = s.filters / s.group;
  const int64_t planes = s.batch * s.filters;

  parallel_for(ctx.threads, planes, [&](int64_t plane) {
    const int64_t n = plane / s.filters;
    const int64_t m = plane % s.filters;
    const float* x_group = x + (n * s.channels + m / group_filters * group_channels) * in_plane;
    const float* w_filter = w + m * group_channels * taps;
    float* y_plane = y + plane * out_plane;
    for (int64_t od = 0; od < ad.output; ++od) {
      for (int64_t oh = 0; oh < ah.output; ++oh) {
        float* row = y_plane + (od * ah.output + oh) * aw.output;
        std::fill(row, row + aw.output, 0.0f);
        for (int64_t c = 0; c < group_channels; ++c) {
          for (int64_t kd = 0; kd < ad.kernel; ++kd) {
            const int64_t id = ad.window_start(od) + kd * ad.dilation;
            if (id < 0 || id >= ad.input) continue;  // zero padding adds nothing
            for (int64_t kh = 0; kh < ah.kernel; ++kh) {
              const int64_t ih = ah.window_start(oh) + kh * ah.dilation;
              if (ih < 0 || ih >= ah.input) continue;
              const float* in_row = x_group + ((c * ad.input + id) * ah.input + ih) * aw.input;
              const float* w_row = w_filter + ((c * ad.kernel + kd) * ah.kernel + kh) * aw.kernel;
              for (int64_t kw = 0; kw < aw.kernel; ++kw) {
                accumulate_tap(row, in_row, w_row[kw], s.columns_reading_input[kw], aw.stride,
                               kw * aw.dilation - aw.pad_begin);
              }
            }
          }
        }
        if (bias) {
          for (int64_t ow = 0; ow < aw.output; ++ow) row[ow] += bias[m];
        }
      }
    }
  });
}

}  // namespace

OMNI_REGISTER_KERNEL(conv_ref, {.op = "Conv", .name = "ref", .prepare = prepare_conv, .run = run_conv});

}  // namespace omni::kernels
