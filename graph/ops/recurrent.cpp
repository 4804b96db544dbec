// LSTM and GRU (ONNX 14): one layer over a sequence, forward, reverse or bidirectional.
//   X [seq, batch, input] (layout 1: [batch, seq, input]); W [dirs, G * hidden, input];
//   R [dirs, G * hidden, hidden]; optional B [dirs, 2 * G * hidden] (W's then R's biases),
//   sequence_lens [batch] (a constant: each batch row's length, steps after it give zeros in
//   Y and leave the state), initial_h [dirs, batch, hidden] (layout 1: [batch, dirs,
//   hidden]), LSTM also initial_c and the peepholes P [dirs, 3 * hidden].
//   Outputs: Y [seq, dirs, batch, hidden] (layout 1: [batch, seq, dirs, hidden]), Y_h (and
//   LSTM's Y_c) shaped as initial_h. G = 4 gates for LSTM (i, o, f, c), 3 for GRU (z, r, h).
// Taken: the default activations (sigmoid for the gates, tanh for the rest), clip, and GRU's
// linear_before_reset either way. Refused as not supported: other activations and
// LSTM's input_forget = 1.
#include "omni/graph/op_schema.h"

namespace omni::graph {
namespace {

void infer_recurrent(InferContext& ctx, int64_t gates, bool lstm) {
  const Node& node = ctx.node();
  const int64_t hidden = node.attr_int("hidden_size", 0);
  ctx.require(hidden > 0, "hidden_size must be positive");
  const std::string direction = node.attr_string("direction", "forward");
  ctx.require(direction == "forward" || direction == "reverse" || direction == "bidirectional",
              "direction '" + direction + "' is not one of forward, reverse, bidirectional");
  const int64_t dirs = direction == "bidirectional" ? 2 : 1;
  const int64_t layout = node.attr_int("layout", 0);
  ctx.require(layout == 0 || layout == 1, "layout must be 0 or 1");
  const std::vector<std::string> defaults = lstm ? std::vector<std::string>{"Sigmoid", "Tanh", "Tanh"}
                                                 : std::vector<std::string>{"Sigmoid", "Tanh"};
  if (const AttrValue* a = node.find_attr("activations")) {
    const auto* names = std::get_if<std::vector<std::string>>(a);
    bool ok = names && (names->size() == defaults.size() || names->size() == 2 * defaults.size());
    for (size_t k = 0; ok && k < names->size(); ++k) ok = (*names)[k] == defaults[k % defaults.size()];
    ctx.require(ok, "activations other than the defaults are not supported");
  }
  ctx.require(!node.find_attr("activation_alpha") && !node.find_attr("activation_beta"),
              "activation_alpha/activation_beta are not supported (the default activations take none)");
  if (lstm) ctx.require(node.attr_int("input_forget", 0) == 0, "input_forget = 1 is not supported");
  if (const AttrValue* clip = node.find_attr("clip")) {
    ctx.require(std::holds_alternative<float>(*clip) && std::get<float>(*clip) > 0, "clip must be a positive float");
  }

  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.has_input(i) && i != 4) ctx.require_dtype(i, {DType::kFloat32});
  }
  const Shape& x = ctx.input_shape(0);
  ctx.require(x.size() == 3, "X must be 3-D, got shape " + to_string(x));
  const int64_t seq = layout == 0 ? x[0] : x[1], batch = layout == 0 ? x[1] : x[0], input = x[2];
  const auto expect = [&](size_t i, const Shape& shape, const char* name) {
    if (!ctx.has_input(i)) return;
    ctx.require(ctx.input_shape(i) == shape,
                std::string(name) + " must be " + to_string(shape) + ", got " + to_string(ctx.input_shape(i)));
  };
  expect(1, {dirs, gates * hidden, input}, "W");
  ctx.require(ctx.has_input(1) && ctx.has_input(2), "W and R are required");
  expect(2, {dirs, gates * hidden, hidden}, "R");
  expect(3, {dirs, 2 * gates * hidden}, "B");
  if (ctx.has_input(4)) {
    ctx.require_dtype(4, {DType::kInt32, DType::kInt64});
    expect(4, {batch}, "sequence_lens");
    for (int64_t len : ctx.constant_ints(4)) {
      ctx.require(len >= 0 && len <= seq, "sequence_lens holds " + std::to_string(len) + ", outside 0.." + std::to_string(seq));
    }
  }
  const Shape state = layout == 0 ? Shape{dirs, batch, hidden} : Shape{batch, dirs, hidden};
  expect(5, state, "initial_h");
  if (lstm) {
    expect(6, state, "initial_c");
    expect(7, {dirs, 3 * hidden}, "P");
  }
  ctx.set_output(0, DType::kFloat32, layout == 0 ? Shape{seq, dirs, batch, hidden} : Shape{batch, seq, dirs, hidden});
  for (size_t k = 1; k < ctx.num_outputs(); ++k) ctx.set_output(k, DType::kFloat32, state);
}

void infer_lstm(InferContext& ctx) { infer_recurrent(ctx, 4, true); }
void infer_gru(InferContext& ctx) { infer_recurrent(ctx, 3, false); }

std::vector<AttrSpec> recurrent_attrs(std::vector<AttrSpec> extra) {
  std::vector<AttrSpec> attrs = {{"hidden_size", AttrType::kInt, std::nullopt, true},
                                 {"direction", AttrType::kString, std::string("forward")},
                                 {"layout", AttrType::kInt, int64_t{0}},
                                 {"activations", AttrType::kStrings},
                                 {"activation_alpha", AttrType::kFloats},
                                 {"activation_beta", AttrType::kFloats},
                                 {"clip", AttrType::kFloat}};
  attrs.insert(attrs.end(), extra.begin(), extra.end());
  return attrs;
}

}  // namespace

OMNI_REGISTER_OP(lstm, {.op = "LSTM",
                        .min_inputs = 3,
                        .max_inputs = 8,
                        .min_outputs = 1,
                        .max_outputs = 3,
                        .attrs = recurrent_attrs({{"input_forget", AttrType::kInt, int64_t{0}}}),
                        .infer = infer_lstm});
OMNI_REGISTER_OP(gru, {.op = "GRU",
                       .min_inputs = 3,
                       .max_inputs = 6,
                       .min_outputs = 1,
                       .max_outputs = 2,
                       .attrs = recurrent_attrs({{"linear_before_reset", AttrType::kInt, int64_t{0}}}),
                       .infer = infer_gru});

}  // namespace omni::graph
