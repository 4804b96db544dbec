// Reference kernels of the ops that change only the shape: the bytes are copied as they are
// (a Session skips the copy: output_is_input0).
#include "omni/kernels/index_util.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {

OMNI_REGISTER_KERNEL(reshape_ref,
                     {.op = "Reshape", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0, .output_is_input0 = true});
OMNI_REGISTER_KERNEL(flatten_ref,
                     {.op = "Flatten", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0, .output_is_input0 = true});
OMNI_REGISTER_KERNEL(squeeze_ref,
                     {.op = "Squeeze", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0, .output_is_input0 = true});
OMNI_REGISTER_KERNEL(unsqueeze_ref,
                     {.op = "Unsqueeze", .name = "ref", .prepare = prepare_stateless, .run = run_copy_input0, .output_is_input0 = true});

}  // namespace omni::kernels
