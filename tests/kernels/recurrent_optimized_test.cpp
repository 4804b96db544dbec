// The SGEMM LSTM/GRU kernels (kernels/gemm/recurrent.cpp) against the reference on random odd
// sizes, every direction, both layouts, GRU both ways of linear_before_reset, LSTM with
// peepholes and clip, on every ISA this CPU runs; 1-4 threads bitwise the same; the reference
// still runs where the SGEMM kernels do not apply (sequence_lens, weights given at run time).
//
// Tolerance. Each gate's pre-activation is a sum of K = input + hidden products (plus biases)
// in float with FMAs against the reference's double sum: within (2 K + 8) u S of each other
// (u = 2^-24, S the sum of the terms' magnitudes, at most K * 0.6 + 1 here: weights in
// [-0.6, 0.6], inputs and states in [-1, 1]). Sigmoid and tanh are 1-Lipschitz, and the error
// of a step reaches the next through the state, so after T steps each output is within
// T (2 K + 8) u S, plus T float roundings of the gate arithmetic, of the reference's.
#include <gtest/gtest.h>

#include <cmath>

#include "optimized_test_util.h"
#include "recurrent_test_util.h"

namespace omni::testing {
namespace {

struct Case {
  bool lstm;
  int64_t seq, batch, input, hidden;
  std::string direction;
  int64_t layout = 0;
  float clip = 0;
  int64_t linear_before_reset = 0;
};

void expect_matches_reference(const Case& c, uint32_t seed) {
  const int64_t dirs = c.direction == "bidirectional" ? 2 : 1;
  const Rnn n = Rnn::random(c.lstm, c.seq, c.batch, c.input, c.hidden, dirs, seed);
  const OpTest op = rnn_op(n, dirs, c.direction, c.layout, {}, c.clip, c.linear_before_reset, true);
  const size_t outputs = c.lstm ? 3 : 2;
  const std::vector<Tensor> expected = OpTest(op).run(outputs);
  const double k = static_cast<double>(c.input + c.hidden);
  const double tolerance = static_cast<double>(c.seq) * ((2 * k + 8) * std::ldexp(1.0, -24) * (0.6 * k + 1) + 1e-6);
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string(c.lstm ? "LSTM " : "GRU ") + c.direction + " layout " + std::to_string(c.layout) +
                 " lbr " + std::to_string(c.linear_before_reset) + " isa " + std::string(kernels::isa_name(isa)));
    const Session session = Session::from_graph(OpTest(op).build(outputs), fastest(1));
    EXPECT_NE(session.steps().at(0).kernel.find("sgemm"), std::string::npos) << "chose " << session.steps()[0].kernel;
    const std::vector<Tensor> one = OpTest(op).run(outputs, fastest(1));
    for (int threads = 2; threads <= kMaxTestThreads; ++threads) {
      const std::vector<Tensor> many = OpTest(op).run(outputs, fastest(threads));
      for (size_t o = 0; o < outputs; ++o) EXPECT_EQ(one[o].bytes, many[o].bytes) << "1 and " << threads << " threads";
    }
    for (size_t o = 0; o < outputs; ++o) {
      const std::vector<float> got = one[o].values<float>(), want = expected[o].values<float>();
      ASSERT_EQ(got.size(), want.size());
      double worst = 0;
      for (size_t i = 0; i < got.size(); ++i) worst = std::max(worst, std::fabs(double(got[i]) - want[i]));
      EXPECT_LE(worst, tolerance) << "output " << o;
    }
  }
}

TEST(RecurrentOptimized, MatchesTheReferenceOnOddSizes) {
  uint32_t seed = 100;
  for (bool lstm : {true, false}) {
    for (const std::string direction : {"forward", "reverse", "bidirectional"}) {
      for (int64_t layout : {0, 1}) {
        expect_matches_reference({lstm, 5, 3, 7, 9, direction, layout}, seed++);
      }
    }
    expect_matches_reference({lstm, 1, 1, 1, 1, "forward"}, seed++);
    expect_matches_reference({lstm, 11, 2, 33, 17, "bidirectional", 0, 0.8f}, seed++);  // clip
  }
  for (int64_t lbr : {0, 1}) {
    expect_matches_reference({false, 6, 4, 13, 19, "forward", 0, 0, lbr}, seed++);
    expect_matches_reference({false, 4, 1, 5, 40, "bidirectional", 1, 0, lbr}, seed++);
  }
}

TEST(RecurrentOptimized, TheReferenceRunsWithSequenceLengthsOrRuntimeWeights) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    const Rnn n = Rnn::random(true, 4, 2, 3, 5, 1, 7);
    const Session lengths = Session::from_graph(rnn_op(n, 1, "forward", 0, {4, 2}, 0, 0, true).build(3), fastest(1));
    EXPECT_EQ(lengths.steps().at(0).kernel, "ref");
    const Session runtime = Session::from_graph(rnn_op(n, 1, "forward").build(3), fastest(1));
    EXPECT_EQ(runtime.steps().at(0).kernel, "ref");
  }
}

}  // namespace
}  // namespace omni::testing
