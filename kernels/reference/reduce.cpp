// Reference ReduceSum / ReduceMean / ReduceMax over any set of axes. One pass over the input
// in memory order; an odometer tracks the output element each input element folds into.
// Float inputs accumulate in double (int64 in int64), in the same order on every run.
#include <algorithm>
#include <cmath>
#include <limits>

#include "omni/graph/op_schema.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

enum class ReduceKind { kSum, kMean, kMax };

struct ReduceState : KernelState {
  ReduceKind kind = ReduceKind::kSum;
  graph::Shape shape;               // input shape
  std::vector<int64_t> out_stride;  // per input dim: its stride in the output, 0 if reduced
  int64_t in_numel = 0, out_numel = 0;
};

// The dims the node reduces (shape inference has already checked the axes).
std::vector<bool> reduced_dims(const PrepareContext& ctx) {
  const graph::Node& node = ctx.node();
  const int64_t rank = static_cast<int64_t>(ctx.input(0).shape.size());
  std::vector<int64_t> axes;
  if (node.op != "ReduceSum") {
    axes = node.attr_ints("axes");
  } else if (ctx.has_input(1)) {
    axes = graph::InferContext(ctx.graph(), node).constant_ints(1);
  }
  if (axes.empty()) {
    const bool noop = node.op == "ReduceSum" && node.attr_int("noop_with_empty_axes", 0) != 0;
    return std::vector<bool>(static_cast<size_t>(rank), !noop);
  }
  std::vector<bool> reduced(static_cast<size_t>(rank), false);
  for (int64_t axis : axes) reduced[graph::normalize_axis(axis, rank, node.label())] = true;
  return reduced;
}

template <ReduceKind kKind>
std::unique_ptr<KernelState> prepare_reduce(const PrepareContext& ctx) {
  auto s = std::make_unique<ReduceState>();
  s->kind = kKind;
  s->shape = ctx.input(0).shape;
  const std::vector<bool> reduced = reduced_dims(ctx);
  s->out_stride.assign(s->shape.size(), 0);
  int64_t stride = 1;  // row-major strides of the keepdims output shape
  for (size_t d = s->shape.size(); d-- > 0;) {
    if (reduced[d]) continue;
    s->out_stride[d] = stride;
    stride *= s->shape[d];
  }
  s->in_numel = graph::numel(s->shape);
  s->out_numel = graph::numel(ctx.output(0).shape);
  // Accumulators (8 bytes each: double or int64), then the odometer's per-dim index.
  s->scratch_bytes = static_cast<size_t>(s->out_numel + static_cast<int64_t>(s->shape.size())) * 8;
  return s;
}

template <typename Acc>
bool is_nan(Acc v) {
  if constexpr (std::numeric_limits<Acc>::has_quiet_NaN) {
    return std::isnan(v);
  } else {
    return false;
  }
}

template <typename T, typename Acc>
void reduce(const ReduceState& s, const T* x, T* y, void* scratch) {
  Acc* acc = static_cast<Acc*>(scratch);
  int64_t* index = reinterpret_cast<int64_t*>(acc + s.out_numel);
  const Acc init = s.kind == ReduceKind::kMax
                       ? (std::numeric_limits<Acc>::has_infinity ? -std::numeric_limits<Acc>::infinity()
                                                                 : std::numeric_limits<Acc>::lowest())
                       : Acc{0};
  std::fill(acc, acc + s.out_numel, init);
  const int64_t rank = static_cast<int64_t>(s.shape.size());
  std::fill(index, index + rank, int64_t{0});

  int64_t out = 0;  // the output element of input element i
  for (int64_t i = 0; i < s.in_numel; ++i) {
    const Acc v = static_cast<Acc>(x[i]);
    if (s.kind != ReduceKind::kMax) {
      acc[out] += v;
    } else if (v > acc[out] || is_nan(v)) {  // once NaN, stays NaN (as numpy's max)
      acc[out] = is_nan(acc[out]) ? acc[out] : v;
    }
    for (int64_t d = rank - 1; d >= 0; --d) {  // advance the odometer
      if (++index[d] < s.shape[d]) {
        out += s.out_stride[d];
        break;
      }
      out -= (s.shape[d] - 1) * s.out_stride[d];
      index[d] = 0;
    }
  }
  // Elements folded into each output; 0 only for an empty input, where the mean is NaN.
  const int64_t count = s.out_numel ? s.in_numel / s.out_numel : 0;
  for (int64_t j = 0; j < s.out_numel; ++j) {
    y[j] = s.kind == ReduceKind::kMean ? static_cast<T>(acc[j] / static_cast<Acc>(count)) : static_cast<T>(acc[j]);
  }
}

void run_reduce(const RunContext& ctx) {
  const auto& s = ctx.state_as<ReduceState>();
  const TensorRef& x = ctx.inputs[0];
  if (x.dtype == DType::kInt64) {
    reduce<int64_t, int64_t>(s, x.as<const int64_t>(), ctx.outputs[0].as<int64_t>(), ctx.scratch);
  } else {
    reduce<float, double>(s, x.as<const float>(), ctx.outputs[0].as<float>(), ctx.scratch);
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(
    reduce_sum_ref, {.op = "ReduceSum", .name = "ref", .prepare = prepare_reduce<ReduceKind::kSum>, .run = run_reduce});
OMNI_REGISTER_KERNEL(reduce_mean_ref, {.op = "ReduceMean",
                                       .name = "ref",
                                       .prepare = prepare_reduce<ReduceKind::kMean>,
                                       .run = run_reduce});
OMNI_REGISTER_KERNEL(
    reduce_max_ref, {.op = "ReduceMax", .name = "ref", .prepare = prepare_reduce<ReduceKind::kMax>, .run = run_reduce});

}  // namespace omni::kernels
