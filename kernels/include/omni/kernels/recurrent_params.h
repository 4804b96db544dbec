// What the LSTM/GRU kernels (kernels/reference/recurrent.cpp, kernels/gemm/recurrent.cpp)
// read of a node at prepare, and where (t, direction, batch row) lives in X, Y and the states
// (graph/ops/recurrent.cpp has the layouts).
#pragma once

#include <cstdint>
#include <string>

#include "omni/kernels/kernel.h"

namespace omni::kernels {

struct RecurrentParams {
  bool lstm = true;
  bool linear_before_reset = false;  // GRU
  int64_t gates = 4, hidden = 0, dirs = 1, seq = 0, batch = 0, input = 0, layout = 0;
  bool reverse = false;  // one direction, run backwards
  float clip = 0;        // 0: no clipping

  // Row of X (and of the SGEMM kernel's projections) for step t of batch row b.
  int64_t x_row(int64_t t, int64_t b) const { return layout == 0 ? t * batch + b : b * seq + t; }
  // Offsets (in floats) of Y's hidden vector for (t, d, b) and of a state's for (d, b).
  int64_t y_at(int64_t t, int64_t d, int64_t b) const {
    return (layout == 0 ? (t * dirs + d) * batch + b : (b * seq + t) * dirs + d) * hidden;
  }
  int64_t state_at(int64_t d, int64_t b) const { return (layout == 0 ? d * batch + b : b * dirs + d) * hidden; }
  // Whether direction d runs from the last step to the first.
  bool backwards(int64_t d) const { return reverse || d == 1; }
};

inline RecurrentParams recurrent_params(const PrepareContext& ctx) {
  const graph::Node& node = ctx.node();
  RecurrentParams p;
  p.lstm = node.op == "LSTM";
  p.gates = p.lstm ? 4 : 3;
  p.linear_before_reset = !p.lstm && node.attr_int("linear_before_reset", 0) != 0;
  p.hidden = node.attr_int("hidden_size", 0);
  const std::string direction = node.attr_string("direction", "forward");
  p.dirs = direction == "bidirectional" ? 2 : 1;
  p.reverse = direction == "reverse";
  p.layout = node.attr_int("layout", 0);
  if (const graph::AttrValue* clip = node.find_attr("clip")) p.clip = std::get<float>(*clip);
  const graph::Shape& x = ctx.input(0).shape;
  p.seq = p.layout == 0 ? x[0] : x[1];
  p.batch = p.layout == 0 ? x[1] : x[0];
  p.input = x[2];
  return p;
}

}  // namespace omni::kernels
