// Reference Pad: for every axis a table from output position to input position (-1: the
// constant), made at prepare; run walks the output in order, one element at a time.
#include <algorithm>
#include <cstring>

#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct PadState : KernelState {
  std::vector<std::vector<int64_t>> source;  // per axis: output position -> input position, or -1
  std::vector<int64_t> in_strides;           // bytes
  size_t element_bytes = 0;
  std::vector<std::byte> value;  // the constant, one element
};

// Where output position `o` of an axis of `n` elements padded by `begin` reads from.
int64_t source_index(int64_t o, int64_t begin, int64_t n, const std::string& mode) {
  const int64_t i = o - begin;
  if (i >= 0 && i < n) return i;
  if (mode == "constant") return -1;
  if (mode == "edge") return std::clamp<int64_t>(i, 0, n - 1);
  if (n == 1) return 0;  // reflect: mirrored about the edges, which are not repeated
  const int64_t period = 2 * (n - 1);
  const int64_t m = ((i % period) + period) % period;
  return m < n ? m : period - m;
}

std::unique_ptr<KernelState> prepare_pad(const PrepareContext& ctx) {
  const graph::Shape& in = ctx.input(0).shape;
  const graph::Shape& out = ctx.output(0).shape;
  const std::vector<int64_t> pads = constant_ints(ctx, 1);
  const std::string mode = ctx.node().attr_string("mode", "constant");
  auto state = std::make_unique<PadState>();
  state->element_bytes = dtype_size(ctx.input(0).dtype);
  state->value.assign(state->element_bytes, std::byte{0});
  if (ctx.has_input(2)) std::memcpy(state->value.data(), ctx.input(2).constant->data(), state->element_bytes);
  state->in_strides = graph::strides_of(in);
  for (int64_t& s : state->in_strides) s *= static_cast<int64_t>(state->element_bytes);
  for (size_t d = 0; d < in.size(); ++d) {
    std::vector<int64_t>& table = state->source.emplace_back(static_cast<size_t>(out[d]));
    for (int64_t o = 0; o < out[d]; ++o) table[static_cast<size_t>(o)] = source_index(o, pads[d], in[d], mode);
  }
  return state;
}

// Writes the output block of axes d.. in order; `src` is the input block it reads when
// `inside`, else the block lies in the padding and gets the constant.
void pad_axes(const PadState& s, size_t d, const std::byte* src, bool inside, std::byte*& dst) {
  if (d == s.source.size()) {
    std::memcpy(dst, inside ? src : s.value.data(), s.element_bytes);
    dst += s.element_bytes;
    return;
  }
  for (const int64_t i : s.source[d]) {
    const bool in = inside && i >= 0;
    pad_axes(s, d + 1, in ? src + i * s.in_strides[d] : src, in, dst);
  }
}

void run_pad(const RunContext& ctx) {
  std::byte* dst = static_cast<std::byte*>(ctx.outputs[0].data);
  pad_axes(ctx.state_as<PadState>(), 0, static_cast<const std::byte*>(ctx.inputs[0].data), true, dst);
}

}  // namespace

OMNI_REGISTER_KERNEL(pad_ref, {.op = "Pad", .name = "ref", .prepare = prepare_pad, .run = run_pad});

}  // namespace omni::kernels
