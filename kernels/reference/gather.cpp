// Reference Gather: for each outer position and each index, one contiguous slice of `inner`
// elements. Indices may be runtime data, so each is bounds-checked here: an index outside
// [-dim, dim) yields a slice of zeros instead of a read out of bounds (run() cannot throw).
#include <cstring>

#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct GatherState : KernelState {
  int64_t outer = 1;        // elements before the axis (product of data dims)
  int64_t dim = 0;          // data's extent along the axis
  int64_t inner_bytes = 0;  // bytes of one slice after the axis
  int64_t num_indices = 0;
};

template <typename Index>
void run_gather(const RunContext& ctx) {
  const auto& s = ctx.state_as<GatherState>();
  const auto* data = static_cast<const std::byte*>(ctx.inputs[0].data);
  const Index* indices = ctx.inputs[1].as<const Index>();
  auto* out = static_cast<std::byte*>(ctx.outputs[0].data);
  const auto slice = static_cast<size_t>(s.inner_bytes);
  for (int64_t o = 0; o < s.outer; ++o) {
    for (int64_t j = 0; j < s.num_indices; ++j) {
      int64_t index = indices[j];
      if (index < 0) index += s.dim;
      std::byte* dst = out + (o * s.num_indices + j) * s.inner_bytes;
      if (index >= 0 && index < s.dim) {
        std::memcpy(dst, data + (o * s.dim + index) * s.inner_bytes, slice);
      } else {
        std::memset(dst, 0, slice);
      }
    }
  }
}

std::unique_ptr<KernelState> prepare_gather(const PrepareContext& ctx) {
  const graph::Shape& data = ctx.input(0).shape;
  const auto axis = static_cast<size_t>(
      graph::normalize_axis(ctx.node().attr_int("axis", 0), static_cast<int64_t>(data.size()), ctx.node().label()));
  auto state = std::make_unique<GatherState>();
  for (size_t d = 0; d < axis; ++d) state->outer *= data[d];
  state->dim = data[axis];
  state->inner_bytes = static_cast<int64_t>(dtype_size(ctx.input(0).dtype));
  for (size_t d = axis + 1; d < data.size(); ++d) state->inner_bytes *= data[d];
  state->num_indices = graph::numel(ctx.input(1).shape);
  return state;
}

void run_gather_any_index(const RunContext& ctx) {
  if (ctx.inputs[1].dtype == DType::kInt64) {
    run_gather<int64_t>(ctx);
  } else {
    run_gather<int32_t>(ctx);
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(gather_ref,
                     {.op = "Gather", .name = "ref", .prepare = prepare_gather, .run = run_gather_any_index});

}  // namespace omni::kernels
