// Reference Softmax along one axis: subtract the max (so exp cannot overflow), exponentiate,
// divide by the sum, which is accumulated in double.
#include <cmath>
#include <limits>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct SoftmaxState : KernelState {
  int64_t outer = 1, length = 1, inner = 1;  // dims before, of and after the axis
};

std::unique_ptr<KernelState> prepare_softmax(const PrepareContext& ctx) {
  auto s = std::make_unique<SoftmaxState>();
  const graph::Shape& x = ctx.input(0).shape;
  const int64_t axis =
      graph::normalize_axis(ctx.node().attr_int("axis", -1), static_cast<int64_t>(x.size()), ctx.node().label());
  s->outer = graph::numel(graph::Shape(x.begin(), x.begin() + axis));
  s->length = x[axis];
  s->inner = graph::numel(graph::Shape(x.begin() + axis + 1, x.end()));
  return s;
}

void run_softmax(const RunContext& ctx) {
  const auto& s = ctx.state_as<SoftmaxState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  for (int64_t o = 0; o < s.outer; ++o) {
    for (int64_t i = 0; i < s.inner; ++i) {
      const int64_t base = o * s.length * s.inner + i;  // element k is at base + k * inner
      float max = -std::numeric_limits<float>::infinity();
      for (int64_t k = 0; k < s.length; ++k) max = std::fmax(max, x[base + k * s.inner]);
      double sum = 0.0;
      for (int64_t k = 0; k < s.length; ++k) {
        const float e = std::exp(x[base + k * s.inner] - max);
        y[base + k * s.inner] = e;
        sum += e;
      }
      for (int64_t k = 0; k < s.length; ++k) {
        y[base + k * s.inner] = static_cast<float>(y[base + k * s.inner] / sum);
      }
    }
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(softmax_ref, {.op = "Softmax", .name = "ref", .prepare = prepare_softmax, .run = run_softmax});

}  // namespace omni::kernels
