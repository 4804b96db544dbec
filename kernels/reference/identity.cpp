// Reference Identity and inference-mode Dropout: copy the input; Dropout's mask is all true.
#include <cstring>

#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

void run_dropout(const RunContext& ctx) {
  run_copy_input0(ctx);
  if (ctx.outputs.size() > 1 && ctx.outputs[1].numel > 0) {
    std::memset(ctx.outputs[1].data, 1, ctx.outputs[1].bytes());  // bool true is the byte 1
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(identity_ref,
                     {.op = "Identity", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0, .output_is_input0 = true});
OMNI_REGISTER_KERNEL(dropout_ref, {.op = "Dropout", .name = "ref", .prepare = prepare_stateless, .run = run_dropout});

}  // namespace omni::kernels
