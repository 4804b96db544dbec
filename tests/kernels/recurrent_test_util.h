// What the LSTM/GRU tests share (recurrent_test.cpp: the reference kernel;
// recurrent_optimized_test.cpp: the SGEMM kernels against it): random parameters and one
// call of the op on them.
#pragma once

#include "op_test.h"

namespace omni::testing {

struct Rnn {
  bool lstm = true;
  int64_t seq = 3, batch = 2, input = 5, hidden = 4;
  std::vector<float> x, w, r, b, p, h0, c0;

  int64_t gates() const { return lstm ? 4 : 3; }
  static Rnn random(bool lstm, int64_t seq, int64_t batch, int64_t input, int64_t hidden, int64_t dirs, uint32_t seed) {
    Rnn n{lstm, seq, batch, input, hidden};
    const int64_t g = n.gates();
    n.x = random_floats(static_cast<size_t>(seq * batch * input), seed);
    n.w = random_floats(static_cast<size_t>(dirs * g * hidden * input), seed + 1, -0.6f, 0.6f);
    n.r = random_floats(static_cast<size_t>(dirs * g * hidden * hidden), seed + 2, -0.6f, 0.6f);
    n.b = random_floats(static_cast<size_t>(dirs * 2 * g * hidden), seed + 3, -0.3f, 0.3f);
    n.p = random_floats(static_cast<size_t>(dirs * 3 * hidden), seed + 4, -0.5f, 0.5f);
    n.h0 = random_floats(static_cast<size_t>(dirs * batch * hidden), seed + 5);
    n.c0 = random_floats(static_cast<size_t>(dirs * batch * hidden), seed + 6);
    return n;
  }
};

// The op on `n` (layout 0 unless `layout`: x is then given [batch, seq, input]), its weights
// (W, R, B, P) as graph inputs or, with constant_weights, as constants (how exports store
// them; the SGEMM kernels take only those).
inline OpTest rnn_op(const Rnn& n, int64_t dirs, const std::string& direction, int64_t layout = 0,
                     const std::vector<int32_t>& lengths = {}, float clip = 0, int64_t linear_before_reset = 0,
                     bool constant_weights = false) {
  const int64_t g = n.gates();
  OpTest t(n.lstm ? "LSTM" : "GRU");
  const Shape xs = layout == 0 ? Shape{n.seq, n.batch, n.input} : Shape{n.batch, n.seq, n.input};
  const Shape state = layout == 0 ? Shape{dirs, n.batch, n.hidden} : Shape{n.batch, dirs, n.hidden};
  t.input(Tensor::f32(xs, n.x));
  const auto weight = [&](Tensor w) -> OpTest& { return constant_weights ? t.constant(std::move(w)) : t.input(std::move(w)); };
  weight(Tensor::f32({dirs, g * n.hidden, n.input}, n.w));
  weight(Tensor::f32({dirs, g * n.hidden, n.hidden}, n.r));
  weight(Tensor::f32({dirs, 2 * g * n.hidden}, n.b));
  if (lengths.empty()) {
    t.no_input();
  } else {
    t.constant(Tensor::i32({n.batch}, lengths));
  }
  t.input(Tensor::f32(state, n.h0));
  if (n.lstm) {
    t.input(Tensor::f32(state, n.c0));
    weight(Tensor::f32({dirs, 3 * n.hidden}, n.p));
  }
  t.attr("hidden_size", n.hidden).attr("direction", direction).attr("layout", layout);
  if (clip > 0) t.attr("clip", clip);
  if (!n.lstm) t.attr("linear_before_reset", linear_before_reset);
  return t;
}

// Runs it: Y, Y_h (and Y_c).
inline std::vector<Tensor> run_rnn(const Rnn& n, int64_t dirs, const std::string& direction, int64_t layout = 0,
                                   const std::vector<int32_t>& lengths = {}, float clip = 0,
                                   int64_t linear_before_reset = 0) {
  return rnn_op(n, dirs, direction, layout, lengths, clip, linear_before_reset).run(n.lstm ? 3 : 2);
}

}  // namespace omni::testing
