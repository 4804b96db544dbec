// FusedConv (ours, made by graph/passes/fuse_conv_activation.cpp): Y = act(Conv(X, W, B) + R).
// Inputs X, W, optional B exactly as Conv's, optional R of Y's shape (a residual added before
// the activation); Conv's attributes, plus `activation`: "" (none) or "Relu".
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_fused_conv(InferContext& ctx) {
  // Conv's own inference (dtypes, window, filters, bias) covers X, W, B and the output.
  const OpSchema* conv = OpRegistry::global().find("Conv");
  ctx.require(conv != nullptr, "needs the Conv op schema");
  conv->infer(ctx);
  const std::string activation = ctx.node().attr_string("activation", "");
  ctx.require(activation.empty() || activation == "Relu", "activation must be \"\" or \"Relu\", not \"" + activation + "\"");
  if (ctx.has_input(3)) {
    const Shape& y = ctx.outputs()[0].second;
    ctx.require(ctx.input_shape(3) == y, "the residual R " + to_string(ctx.input_shape(3)) +
                                             " must have the output's shape " + to_string(y));
  }
}

}  // namespace

OMNI_REGISTER_OP(fused_conv, {.op = "FusedConv",
                              .min_inputs = 2,
                              .max_inputs = 4,
                              .attrs = {{"auto_pad", AttrType::kString, std::string("NOTSET")},
                                        {"dilations", AttrType::kInts},
                                        {"group", AttrType::kInt, int64_t{1}},
                                        {"kernel_shape", AttrType::kInts},
                                        {"pads", AttrType::kInts},
                                        {"strides", AttrType::kInts},
                                        {"activation", AttrType::kString, std::string()},
                                        {"input_scale", AttrType::kFloat, 0.0f}},
                              .infer = infer_fused_conv});

}  // namespace omni::graph
