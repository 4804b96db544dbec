// DABN (graph/ops/dabn.cpp, kernels/reference/dabn.cpp) through a real Session: freeze and
// adapt against an independent computation and a hand-computed case, the routing MLP of an
// unseen embedding, out-of-range tasks, snapshot/restore/reset, and the schema's rejections.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "op_test.h"

namespace omni::testing {
namespace {

// One DABN node's inputs: X [N, C, H, W], K tasks, a routing MLP E -> Hr -> 2C.
struct Dabn {
  Shape x_shape;
  int64_t tasks, hidden, embedding;
  std::vector<float> x, mean, var, gamma, beta, w1, b1, w2, b2;
  float epsilon = 1e-5f, momentum = 0.1f;

  int64_t channels() const { return x_shape[1]; }
  int64_t plane() const { return x_shape[2] * x_shape[3]; }

  static Dabn random(Shape x_shape, int64_t tasks, int64_t hidden = 3, int64_t embedding = 5, uint32_t seed = 1) {
    Dabn d{x_shape, tasks, hidden, embedding};
    const auto c = static_cast<size_t>(x_shape[1]);
    const auto k = static_cast<size_t>(tasks);
    d.x = random_floats(static_cast<size_t>(graph::numel(x_shape)), seed, -2.0f, 3.0f);
    d.mean = random_floats(k * c, seed + 1, -1.0f, 1.0f);
    d.var = random_floats(k * c, seed + 2, 0.2f, 2.0f);
    d.gamma = random_floats(k * c, seed + 3, 0.5f, 1.5f);
    d.beta = random_floats(k * c, seed + 4, -0.5f, 0.5f);
    d.w1 = random_floats(static_cast<size_t>(hidden * embedding), seed + 5);
    d.b1 = random_floats(static_cast<size_t>(hidden), seed + 6);
    d.w2 = random_floats(2 * c * static_cast<size_t>(hidden), seed + 7);
    d.b2 = random_floats(2 * c, seed + 8);
    return d;
  }

  OpTest op() const {
    const int64_t c = channels();
    OpTest t("DABN");
    t.input(Tensor::f32(x_shape, x))
        .input(Tensor::i64({1}, {0}))
        .constant(Tensor::f32({tasks, c}, mean))
        .constant(Tensor::f32({tasks, c}, var))
        .constant(Tensor::f32({tasks, c}, gamma))
        .constant(Tensor::f32({tasks, c}, beta))
        .constant(Tensor::f32({hidden, embedding}, w1))
        .constant(Tensor::f32({hidden}, b1))
        .constant(Tensor::f32({2 * c, hidden}, w2))
        .constant(Tensor::f32({2 * c}, b2))
        .attr("num_tasks", tasks)
        .attr("epsilon", epsilon)
        .attr("momentum", momentum);
    return t;
  }

  Session session() const { return Session::from_graph(op().build(), OpTest::reference_options()); }
};

// Inputs: in0 = X, in1 = task.
void feed(Session& s, const std::vector<float>& x, int64_t task) {
  std::span<float> in = s.input("in0").values<float>();
  ASSERT_EQ(in.size(), x.size());
  std::copy(x.begin(), x.end(), in.begin());
  s.input("in1").values<int64_t>()[0] = task;
}

std::vector<float> run(Session& s, const std::vector<float>& x, int64_t task) {
  feed(s, x, task);
  s.run();
  const auto y = s.output(0).values<const float>();
  return {y.begin(), y.end()};
}

// Y for per-channel statistics and affine, element by element over the flat index.
std::vector<float> normalized(const Dabn& d, const std::vector<float>& x, const std::vector<double>& mean,
                              const std::vector<double>& var, const std::vector<double>& gamma,
                              const std::vector<double>& beta) {
  std::vector<float> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const auto c = static_cast<size_t>((static_cast<int64_t>(i) / d.plane()) % d.channels());
    y[i] = static_cast<float>((x[i] - mean[c]) / std::sqrt(var[c] + d.epsilon) * gamma[c] + beta[c]);
  }
  return y;
}

std::vector<double> row(const std::vector<float>& table, int64_t task, int64_t c) {
  return {table.begin() + task * c, table.begin() + (task + 1) * c};
}

// Biased mean and variance per channel, accumulated over the flat index.
std::pair<std::vector<double>, std::vector<double>> batch_stats(const Dabn& d, const std::vector<float>& x) {
  const auto c = static_cast<size_t>(d.channels());
  std::vector<double> sum(c), sq(c);
  std::vector<double> count(c);
  for (size_t i = 0; i < x.size(); ++i) {
    const auto ch = static_cast<size_t>((static_cast<int64_t>(i) / d.plane()) % d.channels());
    sum[ch] += x[i];
    sq[ch] += double(x[i]) * x[i];
    count[ch] += 1;
  }
  std::vector<double> mean(c), var(c);
  for (size_t k = 0; k < c; ++k) {
    mean[k] = sum[k] / count[k];
    var[k] = sq[k] / count[k] - mean[k] * mean[k];
  }
  return {mean, var};
}

TEST(DABN, FreezeUsesTheTaskRows) {
  const Dabn d = Dabn::random({2, 3, 2, 5}, 2);
  Session s = d.session();
  EXPECT_EQ(s.dabn_mode(), DabnMode::kFreeze);
  for (int64_t task : {0, 1, 0}) {
    const int64_t c = d.channels();
    const auto expected = normalized(d, d.x, row(d.mean, task, c), row(d.var, task, c), row(d.gamma, task, c),
                                     row(d.beta, task, c));
    EXPECT_TRUE(all_close(run(s, d.x, task), expected, 1e-5f, 1e-5f)) << "task " << task;
  }
}

// One channel, X = 1, 2, 3, 4: batch mean 2.5, biased variance 1.25, unbiased 5/3.
// Running mean 0 -> 0.1 * 2.5 = 0.25; running var 1 -> 0.9 + 0.1 * 5/3 = 1.0666...
TEST(DABN, AdaptHandComputed) {
  Dabn d = Dabn::random({1, 1, 2, 2}, 1);
  d.x = {1, 2, 3, 4};
  d.mean = {0};
  d.var = {1};
  d.gamma = {2};
  d.beta = {1};
  d.epsilon = 0;
  Session s = d.session();
  s.set_dabn_mode(DabnMode::kAdapt);
  EXPECT_EQ(s.dabn_mode(), DabnMode::kAdapt);
  const double inv = 1 / std::sqrt(1.25);
  EXPECT_TRUE(all_close(run(s, d.x, 0),
                        {float(-1.5 * inv * 2 + 1), float(-0.5 * inv * 2 + 1), float(0.5 * inv * 2 + 1),
                         float(1.5 * inv * 2 + 1)}));
  const DabnSnapshot snapshot = s.snapshot_dabn();
  const auto stats = snapshot.values();
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_FLOAT_EQ(stats[0], 0.25f);
  EXPECT_FLOAT_EQ(stats[1], 0.9f + 0.1f * 5.0f / 3.0f);

  // Frozen again, the updated statistics normalize: (x - 0.25) / sqrt(1.0666...) * 2 + 1.
  s.set_dabn_mode(DabnMode::kFreeze);
  const std::vector<float> x2 = {0, 1, -1, 2};
  std::vector<float> expected;
  for (float v : x2) expected.push_back(float((v - 0.25) / std::sqrt(0.9 + 0.1 * 5.0 / 3.0) * 2 + 1));
  EXPECT_TRUE(all_close(run(s, x2, 0), expected));
}

// Several adapt runs on one task, against the momentum rule computed here; the other task's
// statistics stay.
TEST(DABN, AdaptUpdatesOnlyTheCurrentTask) {
  const Dabn d = Dabn::random({3, 4, 3, 7}, 2);
  const int64_t c = d.channels();
  const double n = static_cast<double>(d.x_shape[0] * d.plane());
  Session s = d.session();
  s.set_dabn_mode(DabnMode::kAdapt);
  std::vector<double> mean = row(d.mean, 1, c), var = row(d.var, 1, c);
  for (uint32_t step = 0; step < 3; ++step) {
    const std::vector<float> x = random_floats(d.x.size(), 100 + step, -1.0f + step, 2.0f + 2 * step);
    const auto [bm, bv] = batch_stats(d, x);
    const auto expected = normalized(d, x, bm, bv, row(d.gamma, 1, c), row(d.beta, 1, c));
    EXPECT_TRUE(all_close(run(s, x, 1), expected, 1e-5f, 1e-5f)) << "step " << step;
    for (int64_t k = 0; k < c; ++k) {
      mean[k] = 0.9 * mean[k] + 0.1 * bm[k];
      var[k] = 0.9 * var[k] + 0.1 * bv[k] * n / (n - 1);
    }
  }
  const DabnSnapshot snapshot = s.snapshot_dabn();
  const auto stats = snapshot.values();
  ASSERT_EQ(stats.size(), static_cast<size_t>(4 * c));
  for (int64_t k = 0; k < c; ++k) {
    EXPECT_FLOAT_EQ(stats[k], d.mean[k]) << "task 0's mean changed";
    EXPECT_NEAR(stats[c + k], mean[k], 1e-5) << "task 1 mean, channel " << k;
    EXPECT_FLOAT_EQ(stats[2 * c + k], d.var[k]) << "task 0's var changed";
    EXPECT_NEAR(stats[3 * c + k], var[k], 1e-5) << "task 1 var, channel " << k;
  }
}

TEST(DABN, OutOfRangeTaskGivesNaNAndChangesNothing) {
  const Dabn d = Dabn::random({1, 2, 3, 3}, 2);
  Session s = d.session();
  s.set_dabn_mode(DabnMode::kAdapt);
  const DabnSnapshot before = s.snapshot_dabn();
  for (int64_t task : {int64_t{-1}, int64_t{2}, std::numeric_limits<int64_t>::max(), std::numeric_limits<int64_t>::min()}) {
    for (float y : run(s, d.x, task)) EXPECT_TRUE(std::isnan(y)) << "task " << task;
  }
  const DabnSnapshot after = s.snapshot_dabn();
  EXPECT_TRUE(std::equal(before.values().begin(), before.values().end(), after.values().begin(), after.values().end()));
}

// gamma/beta = route_w2 @ relu(route_w1 @ e + route_b1) + route_b2, with the current task's
// statistics; an empty embedding goes back to the task tables.
TEST(DABN, UnseenEmbeddingIsRoutedOnce) {
  const Dabn d = Dabn::random({2, 3, 2, 2}, 2, 4, 6);
  const int64_t c = d.channels();
  const std::vector<float> e = random_floats(6, 77);
  std::vector<double> hidden(4), gamma(c), beta(c);
  for (size_t j = 0; j < 4; ++j) {
    double h = d.b1[j];
    for (size_t i = 0; i < 6; ++i) h += double(d.w1[j * 6 + i]) * e[i];
    hidden[j] = h > 0 ? h : 0;
  }
  for (int64_t o = 0; o < 2 * c; ++o) {
    double v = d.b2[o];
    for (size_t j = 0; j < 4; ++j) v += double(d.w2[o * 4 + j]) * hidden[j];
    (o < c ? gamma[o] : beta[o - c]) = v;
  }
  Session s = d.session();
  s.set_task_embedding(e);
  for (int64_t task : {1, 0}) {
    const auto expected = normalized(d, d.x, row(d.mean, task, c), row(d.var, task, c), gamma, beta);
    EXPECT_TRUE(all_close(run(s, d.x, task), expected, 1e-5f, 1e-5f)) << "task " << task;
  }
  // A wrong length is refused and leaves the embedding in use.
  EXPECT_THROW(s.set_task_embedding(std::vector<float>(5, 1.0f)), Error);
  EXPECT_THROW(s.set_task_embedding({}), Error);
  EXPECT_TRUE(all_close(run(s, d.x, 0), normalized(d, d.x, row(d.mean, 0, c), row(d.var, 0, c), gamma, beta), 1e-5f,
                        1e-5f));
}

TEST(DABN, SnapshotRestoreReset) {
  const Dabn d = Dabn::random({2, 2, 3, 2}, 2);
  Session s = d.session();
  const std::vector<float> trained_output = run(s, d.x, 0);
  const DabnSnapshot trained = s.snapshot_dabn();
  s.set_dabn_mode(DabnMode::kAdapt);
  const std::vector<float> x1 = random_floats(d.x.size(), 5, 0.0f, 4.0f);
  run(s, x1, 0);
  const DabnSnapshot one = s.snapshot_dabn();
  EXPECT_FALSE(std::equal(one.values().begin(), one.values().end(), trained.values().begin()));
  run(s, x1, 0);
  const DabnSnapshot two = s.snapshot_dabn();

  // The adapted statistics change freeze outputs; restore brings back exactly a state.
  s.set_dabn_mode(DabnMode::kFreeze);
  const std::vector<float> after_two = run(s, d.x, 0);
  EXPECT_NE(after_two, trained_output);
  s.restore_dabn(one);
  const DabnSnapshot restored_snapshot = s.snapshot_dabn();
  const auto restored = restored_snapshot.values();
  EXPECT_TRUE(std::equal(restored.begin(), restored.end(), one.values().begin(), one.values().end()));
  s.restore_dabn(two);
  EXPECT_EQ(run(s, d.x, 0), after_two);

  // reset: the model's statistics, bit for bit; the mode stays.
  s.set_dabn_mode(DabnMode::kAdapt);
  s.reset_dabn();
  EXPECT_EQ(s.dabn_mode(), DabnMode::kAdapt);
  s.set_dabn_mode(DabnMode::kFreeze);
  EXPECT_EQ(run(s, d.x, 0), trained_output);

  // Another session of the same model takes the snapshot.
  Session other = d.session();
  other.restore_dabn(two);
  EXPECT_EQ(run(other, d.x, 0), after_two);
}

TEST(DABN, AdaptNeedsTwoValuesPerChannel) {
  Session s = Dabn::random({1, 3, 1, 1}, 1).session();
  EXPECT_THROW(s.set_dabn_mode(DabnMode::kAdapt), Error);
  EXPECT_EQ(s.dabn_mode(), DabnMode::kFreeze);
  s.run();  // frozen, one value per channel is fine
}

TEST(DABN, Rejections) {
  const Dabn d = Dabn::random({1, 2, 2, 2}, 2);
  EXPECT_NO_THROW(d.op().build());
  EXPECT_THROW(d.op().attr("num_tasks", int64_t{3}).build(), Error);  // tables are [2, C]
  EXPECT_THROW(d.op().attr("num_tasks", int64_t{0}).build(), Error);
  EXPECT_THROW(d.op().attr("momentum", 1.5f).build(), Error);
  EXPECT_THROW(d.op().attr("epsilon", -1.0f).build(), Error);
  EXPECT_THROW(d.op().attr("num_tasks", 2.0f).build(), Error);  // wrong attribute type
  EXPECT_THROW(d.op().input(Tensor::f32({1}, {0})).build(), Error);  // 11 inputs

  // Without num_tasks (required).
  OpTest no_tasks("DABN");
  no_tasks.input(Tensor::f32({1, 2, 2, 2}, d.x)).input(Tensor::i64({1}, {0}));
  for (int i = 0; i < 4; ++i) no_tasks.constant(Tensor::f32({2, 2}, d.mean));
  no_tasks.constant(Tensor::f32({3, 5}, d.w1)).constant(Tensor::f32({3}, d.b1));
  no_tasks.constant(Tensor::f32({4, 3}, d.w2)).constant(Tensor::f32({4}, d.b2));
  EXPECT_NO_THROW(OpTest(no_tasks).attr("num_tasks", int64_t{2}).build());
  EXPECT_THROW(no_tasks.build(), Error);

  // Each slot with a wrong dtype, shape or constness.
  auto with = [&](size_t slot, Tensor t, bool constant) {
    OpTest op("DABN");
    for (size_t i = 0; i < 10; ++i) {
      if (i == slot) {
        constant ? op.constant(t) : op.input(t);
        continue;
      }
      const Shape shapes[] = {{1, 2, 2, 2}, {1}, {2, 2}, {2, 2}, {2, 2}, {2, 2}, {3, 5}, {3}, {4, 3}, {4}};
      Tensor same = i == 1 ? Tensor::i64({1}, {0}) : Tensor::f32(shapes[i], std::vector<float>(graph::numel(shapes[i]), 1.0f));
      i < 2 ? op.input(same) : op.constant(same);
    }
    return op.attr("num_tasks", int64_t{2});
  };
  EXPECT_NO_THROW(with(2, Tensor::f32({2, 2}, {0, 0, 0, 0}), true).build());
  EXPECT_THROW(with(0, Tensor::i64({1, 2, 2, 2}, std::vector<int64_t>(8)), false).build(), Error);  // X int64
  EXPECT_THROW(with(0, Tensor::f32({2}, {1, 2}), false).build(), Error);                               // X rank 1
  EXPECT_THROW(with(1, Tensor::i32({1}, {0}), false).build(), Error);                                  // task int32
  EXPECT_THROW(with(1, Tensor::i64({2}, {0, 1}), false).build(), Error);                               // two tasks
  EXPECT_THROW(with(2, Tensor::f32({2, 2}, {0, 0, 0, 0}), false).build(), Error);                      // not constant
  EXPECT_THROW(with(3, Tensor::f32({2, 3}, std::vector<float>(6)), true).build(), Error);              // [K, C+1]
  EXPECT_THROW(with(6, Tensor::f32({15}, std::vector<float>(15)), true).build(), Error);               // w1 rank 1
  EXPECT_THROW(with(7, Tensor::f32({4}, std::vector<float>(4)), true).build(), Error);                 // b1 != Hr
  EXPECT_THROW(with(8, Tensor::f32({4, 4}, std::vector<float>(16)), true).build(), Error);             // w2 [2C, Hr+1]
  EXPECT_THROW(with(9, Tensor::f32({2}, std::vector<float>(2)), true).build(), Error);                 // b2 != 2C
}

}  // namespace
}  // namespace omni::testing
