// DABN (dynamic adaptive batch norm, the OmniAdapt policy's backbone norm; ONNX custom op
// omniadapt::DABN, converters/torch/README.md): a BatchNorm with K per-task running
// statistics and per-task affine parameters, plus the routing MLP that maps an unseen task
// embedding to an affine.
//
//   inputs  0 X [N, C, ...] float   1 task int64, one element (a row of the tables)
//           2 running_mean, 3 running_var, 4 gamma, 5 beta: float [K, C]
//           6 route_w1 [Hr, E], 7 route_b1 [Hr], 8 route_w2 [2C, Hr], 9 route_b2 [2C]
//   attrs   epsilon (1e-5), momentum (0.1, PyTorch's convention: the new batch's weight),
//           num_tasks (K, required)
//   output  Y, X's shape
//
// Statistics are per channel over every other axis. Inputs 2-9 must be constants: the
// runtime keeps its own mutable copy of the statistics and "reset" returns to these.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_dabn(InferContext& ctx) {
  const Node& node = ctx.node();
  const int64_t num_tasks = node.attr_int("num_tasks", 0);
  ctx.require(num_tasks >= 1, "num_tasks must be at least 1, got " + std::to_string(num_tasks));
  const float epsilon = node.attr_float("epsilon", 1e-5f);
  ctx.require(epsilon >= 0.0f, "epsilon must be >= 0, got " + std::to_string(epsilon));
  const float momentum = node.attr_float("momentum", 0.1f);
  ctx.require(momentum >= 0.0f && momentum <= 1.0f, "momentum must be in [0, 1], got " + std::to_string(momentum));

  ctx.require_dtype(0, {DType::kFloat32});
  const Shape& x = ctx.input_shape(0);
  ctx.require(x.size() >= 2, "X must be [N, C, ...], got " + to_string(x));
  const int64_t channels = x[1];

  ctx.require_dtype(1, {DType::kInt64});
  ctx.require(ctx.input_shape(1).size() <= 1 && numel(ctx.input_shape(1)) == 1,
              "task must hold one int64 (shape [1]), got " + to_string(ctx.input_shape(1)));

  const char* names[] = {"X", "task", "running_mean", "running_var", "gamma", "beta",
                         "route_w1", "route_b1", "route_w2", "route_b2"};
  for (size_t i = 2; i < 10; ++i) {
    ctx.require_dtype(i, {DType::kFloat32});
    ctx.require(ctx.input(i).is_constant(), std::string(names[i]) + " ('" + ctx.input(i).name +
                                                "') must be a constant (an initializer)");
  }
  for (size_t i = 2; i < 6; ++i) {
    ctx.require(ctx.input_shape(i) == Shape{num_tasks, channels},
                std::string(names[i]) + " " + to_string(ctx.input_shape(i)) + " must be [num_tasks, C] = [" +
                    std::to_string(num_tasks) + ", " + std::to_string(channels) + "]");
  }
  const Shape& w1 = ctx.input_shape(6);
  ctx.require(w1.size() == 2 && w1[0] >= 1 && w1[1] >= 1, "route_w1 must be [hidden, embedding], got " + to_string(w1));
  const int64_t hidden = w1[0];
  auto require_shape = [&](size_t i, const Shape& want) {
    ctx.require(ctx.input_shape(i) == want,
                std::string(names[i]) + " " + to_string(ctx.input_shape(i)) + " must be " + to_string(want));
  };
  require_shape(7, {hidden});
  require_shape(8, {2 * channels, hidden});
  require_shape(9, {2 * channels});
  ctx.set_output(0, DType::kFloat32, x);
}

}  // namespace

OMNI_REGISTER_OP(dabn, {.op = "DABN",
                        .min_inputs = 10,
                        .max_inputs = 10,
                        .attrs = {{"epsilon", AttrType::kFloat, 1e-5f},
                                  {"momentum", AttrType::kFloat, 0.1f},
                                  {"num_tasks", AttrType::kInt, std::nullopt, true}},
                        .infer = infer_dabn});

}  // namespace omni::graph
