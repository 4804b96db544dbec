// Pooling: MaxPool and AveragePool (sliding windows, graph/spatial.h's arithmetic) and
// GlobalMaxPool / GlobalAveragePool (one window over all spatial dims). X [N, C, spatial...]
// gives Y [N, C, out...] of X's dtype, and MaxPool's optional Indices (int64) of Y's shape.
// float32 everywhere; MaxPool also on int8 and uint8 (as ONNX) and int32/int64 (beyond ONNX).
#include "omni/graph/op_schema.h"
#include "omni/graph/spatial.h"

namespace omni::graph {
namespace {

void require_pool_input(InferContext& ctx, size_t min_rank) {
  if (ctx.node().op == "MaxPool") {
    ctx.require_dtype(0, {DType::kFloat32, DType::kInt8, DType::kUInt8, DType::kInt32, DType::kInt64});
  } else {
    ctx.require_dtype(0, {DType::kFloat32});
  }
  ctx.require(ctx.input_shape(0).size() >= min_rank, "X must be [N, C, spatial...] of rank at least " +
                                                         std::to_string(min_rank) + ", got " +
                                                         to_string(ctx.input_shape(0)));
}

void infer_window_pool(InferContext& ctx) {
  require_pool_input(ctx, 3);
  const Node& node = ctx.node();
  if (node.op == "MaxPool") {
    const int64_t storage_order = node.attr_int("storage_order", 0);
    ctx.require(storage_order == 0 || storage_order == 1,
                "storage_order must be 0 or 1, got " + std::to_string(storage_order));
  } else {
    const int64_t count_include_pad = node.attr_int("count_include_pad", 0);
    ctx.require(count_include_pad == 0 || count_include_pad == 1,
                "count_include_pad must be 0 or 1, got " + std::to_string(count_include_pad));
  }
  const int64_t ceil_mode = node.attr_int("ceil_mode", 0);
  ctx.require(ceil_mode == 0 || ceil_mode == 1, "ceil_mode must be 0 or 1, got " + std::to_string(ceil_mode));
  const Shape& x = ctx.input_shape(0);
  Shape y = {x[0], x[1]};
  for (int64_t d :
       window_output_dims(window_geometry(node, Shape(x.begin() + 2, x.end()), node.attr_ints("kernel_shape")))) {
    y.push_back(d);
  }
  ctx.set_output(0, ctx.input_dtype(0), y);
  if (ctx.num_outputs() == 2) ctx.set_output(1, DType::kInt64, y);  // MaxPool's Indices
}

void infer_global_pool(InferContext& ctx) {
  require_pool_input(ctx, 2);
  Shape y = ctx.input_shape(0);
  for (size_t i = 2; i < y.size(); ++i) y[i] = 1;
  ctx.set_output(0, DType::kFloat32, y);
}

// The attributes both window pools share; each op adds its own.
std::vector<AttrSpec> window_pool_attrs(std::vector<AttrSpec> extra) {
  std::vector<AttrSpec> attrs = {{"auto_pad", AttrType::kString, std::string("NOTSET")},
                                 {"ceil_mode", AttrType::kInt, int64_t{0}},
                                 {"kernel_shape", AttrType::kInts, std::nullopt, true},
                                 {"pads", AttrType::kInts},
                                 {"strides", AttrType::kInts}};
  attrs.insert(attrs.end(), extra.begin(), extra.end());
  return attrs;
}

}  // namespace

OMNI_REGISTER_OP(max_pool, {.op = "MaxPool",
                            .max_outputs = 2,  // Y, Indices
                            .attrs = window_pool_attrs({{"dilations", AttrType::kInts},
                                                        {"storage_order", AttrType::kInt, int64_t{0}}}),
                            .infer = infer_window_pool});
// Opset 17's AveragePool has no dilations (they came in opset 19).
OMNI_REGISTER_OP(average_pool, {.op = "AveragePool",
                                .attrs = window_pool_attrs({{"count_include_pad", AttrType::kInt, int64_t{0}}}),
                                .infer = infer_window_pool});
OMNI_REGISTER_OP(global_max_pool, {.op = "GlobalMaxPool", .infer = infer_global_pool});
OMNI_REGISTER_OP(global_average_pool, {.op = "GlobalAveragePool", .infer = infer_global_pool});

}  // namespace omni::graph
