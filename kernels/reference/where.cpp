// Reference kernel for Where(condition, X, Y) with numpy broadcasting. It only moves
// elements, so it works on bit patterns of the element's size and serves every dtype.
#include <array>
#include <cstdint>

#include "omni/error.h"
#include "omni/kernels/broadcast.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct WhereState;
using WhereLoop = void (*)(const WhereState&, const RunContext&);

struct WhereState : KernelState {
  Broadcast<3> broadcast;
  WhereLoop loop = nullptr;
};

// Bits: an unsigned integer of the element's size. Any nonzero condition byte is true (a
// bool byte from an untrusted file may hold something other than 1).
template <typename Bits>
void where_loop(const WhereState& state, const RunContext& ctx) {
  const uint8_t* condition = ctx.inputs[0].as<const uint8_t>();
  const Bits* x = ctx.inputs[1].as<const Bits>();
  const Bits* y = ctx.inputs[2].as<const Bits>();
  Bits* out = ctx.outputs[0].as<Bits>();
  state.broadcast.run([&](int64_t i, const std::array<int64_t, 3>& in) {
    out[i] = condition[in[0]] != 0 ? x[in[1]] : y[in[2]];
  });
}

void run_where(const RunContext& ctx) {
  const auto& state = ctx.state_as<WhereState>();
  state.loop(state, ctx);
}

std::unique_ptr<KernelState> prepare_where(const PrepareContext& ctx) {
  auto state = std::make_unique<WhereState>();
  state->broadcast = Broadcast<3>({ctx.input(0).shape, ctx.input(1).shape, ctx.input(2).shape}, ctx.output(0).shape);
  switch (dtype_size(ctx.output(0).dtype)) {
    case 1: state->loop = where_loop<uint8_t>; break;
    case 2: state->loop = where_loop<uint16_t>; break;
    case 4: state->loop = where_loop<uint32_t>; break;
    case 8: state->loop = where_loop<uint64_t>; break;
    default:
      throw Error(ctx.node().label() + ": no reference kernel for dtype " + std::string(dtype_name(ctx.output(0).dtype)));
  }
  return state;
}

}  // namespace

OMNI_REGISTER_KERNEL(where_ref, {.op = "Where", .name = "ref", .prepare = prepare_where, .run = run_where});

}  // namespace omni::kernels
