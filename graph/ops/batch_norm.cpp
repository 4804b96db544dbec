// BatchNormalization, inference form (ONNX opset 15): Y = scale * (X - mean) / sqrt(var + epsilon) + B
// per channel (dim 1). Training mode is rejected here; the ONNX converter lowers it to other ops
// when only Y is read (converters/onnx/src/op_versions.cpp, lower_training_batch_norm).
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_batch_norm(InferContext& ctx) {
  const int64_t training_mode = ctx.node().attr_int("training_mode", 0);
  ctx.require(training_mode == 0, "training_mode=" + std::to_string(training_mode) +
                                      " is not supported: only inference (training_mode=0) is");
  ctx.require(ctx.num_outputs() == 1,
              "inference gives only Y; the running mean/var outputs exist in training "
              "mode only, got " +
                  std::to_string(ctx.num_outputs()) + " outputs");
  for (size_t i = 0; i < ctx.num_inputs(); ++i) ctx.require_dtype(i, {DType::kFloat32});
  const Shape& x = ctx.input_shape(0);
  ctx.require(x.size() >= 2, "X must be [N, C, ...], got " + to_string(x));
  const char* names[] = {"X", "scale", "B", "input_mean", "input_var"};
  for (size_t i = 1; i < 5; ++i) {
    ctx.require(ctx.input_shape(i) == Shape{x[1]}, std::string(names[i]) + " " + to_string(ctx.input_shape(i)) +
                                                       " must be [" + std::to_string(x[1]) + "], one per channel");
  }
  ctx.set_output(0, DType::kFloat32, x);
}

}  // namespace

OMNI_REGISTER_OP(batch_norm, {.op = "BatchNormalization",
                              .min_inputs = 5,
                              .max_inputs = 5,
                              .max_outputs = 3,  // so a request for the training outputs gets a clear message
                              .attrs = {{"epsilon", AttrType::kFloat, 1e-5f},
                                        {"momentum", AttrType::kFloat, 0.9f},  // training only: ignored
                                        {"training_mode", AttrType::kInt, int64_t{0}}},
                              .infer = infer_batch_norm});

}  // namespace omni::graph
