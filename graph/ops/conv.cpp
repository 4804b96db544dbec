// Conv (ONNX opset 11+): X [N, C, spatial...] * W [M, C / group, kernel...] (+ B [M]) gives
// Y [N, M, out...]; the window arithmetic is graph/spatial.h's. input_scale (ours, as Gemm's:
// omni-convert --precision int8) is X's calibrated int8 scale; 0, the default, is none.
#include "omni/graph/op_schema.h"
#include "omni/graph/spatial.h"

namespace omni::graph {
namespace {

void infer_conv(InferContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i)) ctx.require_dtype(i, {DType::kFloat32});
  }
  const Shape& x = ctx.input_shape(0);
  const Shape& w = ctx.input_shape(1);
  ctx.require(x.size() >= 3, "X must be [N, C, spatial...] with at least one spatial dim, got " + to_string(x));
  ctx.require(w.size() == x.size(), "W " + to_string(w) + " must have the rank of X " + to_string(x));

  const int64_t group = ctx.node().attr_int("group", 1);
  const int64_t channels = x[1];
  const int64_t filters = w[0];
  ctx.require(group >= 1, "group must be at least 1, got " + std::to_string(group));
  ctx.require(channels % group == 0,
              "X's " + std::to_string(channels) + " channels do not divide into " + std::to_string(group) + " groups");
  ctx.require(channels / group == w[1], "W " + to_string(w) + " expects " + std::to_string(w[1]) +
                                            " input channels per group, X has " + std::to_string(channels) +
                                            " channels in " + std::to_string(group) + " groups");
  ctx.require(filters % group == 0,
              "W's " + std::to_string(filters) + " filters do not divide into " + std::to_string(group) + " groups");

  const std::vector<int64_t> kernel(w.begin() + 2, w.end());
  if (ctx.node().find_attr("kernel_shape")) {
    const std::vector<int64_t> declared = ctx.node().attr_ints("kernel_shape");
    ctx.require(declared == kernel,
                "kernel_shape " + to_string(declared) + " does not match W's spatial dims " + to_string(kernel));
  }
  if (ctx.has_input(2)) {
    const Shape& b = ctx.input_shape(2);
    ctx.require(b == Shape{filters},
                "B " + to_string(b) + " must be [" + std::to_string(filters) + "], one per filter");
  }

  Shape y = {x[0], filters};
  for (int64_t d : window_output_dims(window_geometry(ctx.node(), Shape(x.begin() + 2, x.end()), kernel))) {
    y.push_back(d);
  }
  ctx.set_output(0, DType::kFloat32, y);
}

}  // namespace

OMNI_REGISTER_OP(conv, {.op = "Conv",
                        .min_inputs = 2,
                        .max_inputs = 3,
                        .attrs = {{"auto_pad", AttrType::kString, std::string("NOTSET")},
                                  {"dilations", AttrType::kInts},
                                  {"group", AttrType::kInt, int64_t{1}},
                                  {"kernel_shape", AttrType::kInts},
                                  {"pads", AttrType::kInts},
                                  {"strides", AttrType::kInts},
                                  {"input_scale", AttrType::kFloat, 0.0f}},
                        .infer = infer_conv});

}  // namespace omni::graph
