// Reference kernels of the ops that change only the shape: the bytes are copied as they are.
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {

OMNI_REGISTER_KERNEL(reshape_ref,
                     {.op = "Reshape", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0});
OMNI_REGISTER_KERNEL(flatten_ref,
                     {.op = "Flatten", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0});
OMNI_REGISTER_KERNEL(squeeze_ref,
                     {.op = "Squeeze", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0});
OMNI_REGISTER_KERNEL(unsqueeze_ref,
                     {.op = "Unsqueeze", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0});

}  // namespace omni::kernels
