// LSTM and GRU: one step of each worked out from ONNX's equations here (GRU both ways of
// linear_before_reset, LSTM with peepholes and clip), then the properties that tie the
// kernel's bookkeeping together on random odd sizes: reverse = forward over the reversed
// sequence, bidirectional = the two directions side by side, layout 1 = layout 0 transposed,
// sequence_lens = the truncated sequence with zeros after it; and what the ops refuse.
#include <gtest/gtest.h>

#include <cmath>

#include "recurrent_test_util.h"

namespace omni::testing {
namespace {

double sigmoid(double v) { return 1 / (1 + std::exp(-v)); }

// One hidden unit, input size 1, one step, by the ONNX equations.
TEST(Recurrent, OneStepOfEachCellByTheEquations) {
  // GRU: gates z, r, h; W = [wz, wr, wh], R likewise, B = [Wb z r h, Rb z r h].
  Rnn gru{false, 1, 1, 1, 1};
  gru.x = {0.5f};
  gru.w = {0.3f, -0.2f, 0.8f};
  gru.r = {0.1f, 0.4f, -0.6f};
  gru.b = {0.05f, -0.1f, 0.2f, 0.3f, 0.15f, -0.25f};
  gru.h0 = {0.7f};
  const double x = 0.5, h = 0.7;
  const double z = sigmoid(0.3 * x + 0.1 * h + 0.05 + 0.3), r = sigmoid(-0.2 * x + 0.4 * h - 0.1 + 0.15);
  for (int64_t lbr : {0, 1}) {
    const double candidate = lbr ? std::tanh(0.8 * x + 0.2 + r * (-0.6 * h - 0.25))
                                 : std::tanh(0.8 * x + 0.2 + -0.6 * (r * h) - 0.25);
    const double expected = (1 - z) * candidate + z * h;
    const auto out = run_rnn(gru, 1, "forward", 0, {}, 0, lbr);
    EXPECT_NEAR(out[0].values<float>()[0], expected, 1e-6) << "linear_before_reset " << lbr;
    EXPECT_NEAR(out[1].values<float>()[0], expected, 1e-6);
  }
  // LSTM: gates i, o, f, c; peepholes i, o, f; clip 0.9 bounds every pre-activation.
  Rnn lstm{true, 1, 1, 1, 1};
  lstm.x = {0.5f};
  lstm.w = {0.3f, -0.2f, 0.8f, 1.9f};
  lstm.r = {0.1f, 0.4f, -0.6f, 0.2f};
  lstm.b = {0.05f, -0.1f, 0.2f, 0.3f, 0.15f, -0.25f, 0.1f, 0.0f};
  lstm.p = {0.2f, -0.3f, 0.4f};
  lstm.h0 = {0.7f};
  lstm.c0 = {-0.4f};
  const double c = -0.4;
  const auto clip = [](double v) { return std::clamp(v, -0.9, 0.9); };
  const double i = sigmoid(clip(0.3 * x + 0.1 * h + 0.05 + 0.15 + 0.2 * c));
  const double f = sigmoid(clip(0.8 * x - 0.6 * h + 0.2 + 0.1 + 0.4 * c));
  const double g = std::tanh(clip(1.9 * x + 0.2 * h + 0.3 + 0.0));
  const double c1 = f * c + i * g;
  const double o = sigmoid(clip(-0.2 * x + 0.4 * h - 0.1 - 0.25 - 0.3 * c1));
  const auto out = run_rnn(lstm, 1, "forward", 0, {}, 0.9f);
  EXPECT_NEAR(out[0].values<float>()[0], o * std::tanh(c1), 1e-6);
  EXPECT_NEAR(out[2].values<float>()[0], c1, 1e-6);
}

// Element (t, b) of x [seq, batch, input] in `n`, for building related inputs.
std::vector<float> reversed_in_time(const Rnn& n, const std::vector<float>& v, int64_t width) {
  std::vector<float> out(v.size());
  for (int64_t t = 0; t < n.seq; ++t)
    for (int64_t k = 0; k < n.batch * width; ++k)
      out[static_cast<size_t>((n.seq - 1 - t) * n.batch * width + k)] = v[static_cast<size_t>(t * n.batch * width + k)];
  return out;
}

TEST(Recurrent, ReverseIsForwardOverTheReversedSequence) {
  for (bool lstm : {true, false}) {
    Rnn n = Rnn::random(lstm, 5, 3, 7, 6, 1, 10);
    const auto backward = run_rnn(n, 1, "reverse");
    Rnn flipped = n;
    flipped.x = reversed_in_time(n, n.x, n.input);
    const auto forward = run_rnn(flipped, 1, "forward");
    EXPECT_EQ(backward[0].values<float>(), reversed_in_time(n, forward[0].values<float>(), n.hidden)) << lstm;
    EXPECT_EQ(backward[1].values<float>(), forward[1].values<float>());
  }
}

// Direction d's slice of a [dirs, rows...] parameter.
std::vector<float> slice(const std::vector<float>& v, int64_t dirs, int64_t d) {
  const size_t per = v.size() / static_cast<size_t>(dirs);
  return {v.begin() + static_cast<std::ptrdiff_t>(per * d), v.begin() + static_cast<std::ptrdiff_t>(per * (d + 1))};
}

TEST(Recurrent, BidirectionalIsBothDirectionsSideBySide) {
  for (bool lstm : {true, false}) {
    const Rnn n = Rnn::random(lstm, 4, 2, 3, 5, 2, 20);
    const auto both = run_rnn(n, 2, "bidirectional");
    for (int64_t d = 0; d < 2; ++d) {
      Rnn one = n;
      for (auto* v : {&one.w, &one.r, &one.b, &one.p, &one.h0, &one.c0}) *v = slice(*v, 2, d);
      const auto single = run_rnn(one, 1, d == 0 ? "forward" : "reverse");
      const std::vector<float> y = both[0].values<float>(), ys = single[0].values<float>();
      for (int64_t t = 0; t < n.seq; ++t)
        for (int64_t k = 0; k < n.batch * n.hidden; ++k)
          ASSERT_EQ(y[static_cast<size_t>((t * 2 + d) * n.batch * n.hidden + k)], ys[static_cast<size_t>(t * n.batch * n.hidden + k)]);
      EXPECT_EQ(slice(both[1].values<float>(), 2, d), single[1].values<float>()) << lstm << " dir " << d;
    }
  }
}

TEST(Recurrent, LayoutOneIsLayoutZeroTransposed) {
  for (bool lstm : {true, false}) {
    const Rnn n = Rnn::random(lstm, 3, 4, 5, 3, 1, 30);
    const auto seq_major = run_rnn(n, 1, "forward");
    // x, h0, c0 to [batch, seq | dirs, ...]; dirs = 1 makes the states' transpose a reshape.
    Rnn batch_major = n;
    for (int64_t t = 0; t < n.seq; ++t)
      for (int64_t b = 0; b < n.batch; ++b)
        for (int64_t k = 0; k < n.input; ++k)
          batch_major.x[static_cast<size_t>((b * n.seq + t) * n.input + k)] = n.x[static_cast<size_t>((t * n.batch + b) * n.input + k)];
    const auto out = run_rnn(batch_major, 1, "forward", 1);
    const std::vector<float> y0 = seq_major[0].values<float>(), y1 = out[0].values<float>();
    for (int64_t t = 0; t < n.seq; ++t)
      for (int64_t b = 0; b < n.batch; ++b)
        for (int64_t j = 0; j < n.hidden; ++j)
          ASSERT_EQ(y1[static_cast<size_t>((b * n.seq + t) * n.hidden + j)], y0[static_cast<size_t>((t * n.batch + b) * n.hidden + j)]);
    EXPECT_EQ(out[1].values<float>(), seq_major[1].values<float>());
  }
}

TEST(Recurrent, SequenceLengthsStopEachRowAndZeroTheRest) {
  for (const std::string direction : {"forward", "reverse"}) {
    for (bool lstm : {true, false}) {
      const Rnn n = Rnn::random(lstm, 6, 2, 3, 4, 1, 40);
      const auto out = run_rnn(n, 1, direction, 0, {6, 3});
      const std::vector<float> y = out[0].values<float>(), y_h = out[1].values<float>();
      // Row 1 alone over its first 3 steps.
      Rnn row{lstm, 3, 1, n.input, n.hidden};
      row.x.clear();
      for (int64_t t = 0; t < 3; ++t)
        for (int64_t k = 0; k < n.input; ++k) row.x.push_back(n.x[static_cast<size_t>((t * 2 + 1) * n.input + k)]);
      row.w = n.w, row.r = n.r, row.b = n.b, row.p = n.p;
      row.h0 = {n.h0.begin() + n.hidden, n.h0.end()};
      row.c0 = {n.c0.begin() + n.hidden, n.c0.end()};
      const auto alone = run_rnn(row, 1, direction);
      const std::vector<float> ya = alone[0].values<float>();
      for (int64_t t = 0; t < 6; ++t)
        for (int64_t j = 0; j < n.hidden; ++j) {
          const float got = y[static_cast<size_t>((t * 2 + 1) * n.hidden + j)];
          ASSERT_EQ(got, t < 3 ? ya[static_cast<size_t>(t * n.hidden + j)] : 0.0f) << direction << " t " << t;
        }
      EXPECT_EQ(std::vector<float>(y_h.begin() + n.hidden, y_h.end()), alone[1].values<float>()) << direction;
    }
  }
}

TEST(Recurrent, Rejections) {
  const Rnn n = Rnn::random(true, 2, 1, 3, 2, 1, 50);
  const auto lstm = [&] {
    OpTest t("LSTM");
    t.input(Tensor::f32({2, 1, 3}, n.x)).input(Tensor::f32({1, 8, 3}, n.w)).input(Tensor::f32({1, 8, 2}, n.r));
    t.attr("hidden_size", int64_t{2});
    return t;
  };
  EXPECT_NO_THROW(lstm().build(3));
  EXPECT_THROW(lstm().attr("activations", std::vector<std::string>{"Relu", "Tanh", "Tanh"}).build(), Error);
  EXPECT_THROW(lstm().attr("input_forget", int64_t{1}).build(), Error);
  EXPECT_THROW(lstm().attr("direction", std::string("sideways")).build(), Error);
  EXPECT_THROW(lstm().attr("hidden_size", int64_t{3}).build(), Error);  // W is 4 x 2 rows
  EXPECT_THROW(lstm().no_input().constant(Tensor::i32({1}, {3})).build(), Error);  // longer than seq
  EXPECT_THROW(lstm().no_input().input(Tensor::i32({1}, {2})).build(), Error);     // lengths at run time
}

}  // namespace
}  // namespace omni::testing
