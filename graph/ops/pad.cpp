// Pad (ONNX 13): pads (a constant int64 [2 * rank]: every axis's begin counts, then every
// axis's end counts; negative ones crop) and mode: "constant" (the optional scalar
// constant_value input, a constant; 0 if absent), "reflect" (mirrored about the edge, the
// edge not repeated) or "edge" (the edge repeated). Older versions (pads and value as
// attributes) are rewritten to this form by the converter.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_pad(InferContext& ctx) {
  const Shape& in = ctx.input_shape(0);
  const auto rank = static_cast<int64_t>(in.size());
  const std::vector<int64_t> pads = ctx.constant_ints(1);
  ctx.require(static_cast<int64_t>(pads.size()) == 2 * rank,
              "pads has " + std::to_string(pads.size()) + " values, expected 2 x rank = " + std::to_string(2 * rank));
  const std::string mode = ctx.node().attr_string("mode", "constant");
  ctx.require(mode == "constant" || mode == "reflect" || mode == "edge",
              "mode '" + mode + "' is not supported (constant, reflect, edge)");
  if (ctx.has_input(2)) {
    ctx.require(ctx.input_shape(2).empty() || (ctx.input_shape(2).size() == 1 && ctx.input_shape(2)[0] == 1),
                "constant_value must be a scalar, got shape " + to_string(ctx.input_shape(2)));
    ctx.require(ctx.input_dtype(2) == ctx.input_dtype(0), "constant_value's dtype differs from the data's");
    ctx.constant_float_scalar(2);  // must be a constant
  }
  Shape out(in.size());
  for (int64_t d = 0; d < rank; ++d) {
    out[d] = in[d] + pads[d] + pads[d + rank];
    ctx.require(out[d] >= 0, "pads " + to_string(pads) + " crop more than axis " + std::to_string(d) + " holds");
    // Reflect and edge read the input along a padded axis: it must not be empty there.
    ctx.require(mode == "constant" || in[d] > 0 || (pads[d] == 0 && pads[d + rank] == 0),
                "mode '" + mode + "' pads axis " + std::to_string(d) + ", which is empty");
  }
  ctx.set_output(0, ctx.input_dtype(0), std::move(out));
}

}  // namespace

OMNI_REGISTER_OP(pad, {.op = "Pad",
                       .min_inputs = 2,
                       .max_inputs = 3,
                       .attrs = {{"mode", AttrType::kString, std::string("constant")}},
                       .infer = infer_pad});

}  // namespace omni::graph
