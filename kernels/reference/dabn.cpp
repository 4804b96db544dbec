// Reference DABN (graph/ops/dabn.cpp), a stateful kernel. Per channel c, with t = task:
//   freeze: Y = (X - mean[t][c]) * gamma[c] / sqrt(var[t][c] + epsilon) + beta[c]
//   adapt:  the same with the run's batch statistics (biased variance over every axis but
//           C), then mean[t] and var[t] move towards them by `momentum` (PyTorch's rule:
//           the variance fed in is the unbiased one, n / (n - 1)).
// gamma/beta are task t's table rows, or the affine routed from a task embedding by
// SetTaskEmbedding (the routing MLP runs there, once, never in run()). mean/var are this
// session's copy of the model's statistics. A task outside [0, num_tasks) (a raw write of the
// `task` input) fills Y with NaN and changes nothing: run() never reads outside the tables.
// Batch statistics are summed in double, in a fixed order. SaveState writes running_mean then
// running_var, [num_tasks, C] each: the layout omni::DabnSnapshot::values() documents, which
// every DABN kernel keeps.
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <tuple>
#include <variant>
#include <vector>

#include "omni/error.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct DabnState : KernelState {
  int64_t batch = 0, channels = 0, plane = 0;  // plane: elements per (n, c)
  int64_t num_tasks = 0, hidden = 0, embedding = 0;
  float epsilon = 1e-5f;
  float momentum = 0.1f;
  // The model's constants (not copied): the trained statistics and the routing MLP.
  const float* trained_mean = nullptr;
  const float* trained_var = nullptr;
  const float* route_w1 = nullptr;
  const float* route_b1 = nullptr;
  const float* route_w2 = nullptr;
  const float* route_b2 = nullptr;
  // This session's statistics [num_tasks, C]; adapt-mode runs change them.
  std::vector<float> running_mean, running_var;
  // The affine routed from a task embedding, [C] each, used instead of the tables if set.
  std::vector<float> routed_gamma, routed_beta;
  std::vector<double> hidden_units;  // the routing MLP's hidden layer, kept between uses
  bool use_routed = false;
  bool adapt = false;

  int64_t values_per_channel() const { return batch * plane; }
};

const float* constant_floats(const PrepareContext& ctx, size_t i) { return ctx.input(i).constant->as<float>(); }

std::unique_ptr<KernelState> prepare_dabn(const PrepareContext& ctx) {
  auto s = std::make_unique<DabnState>();
  const graph::Shape& x = ctx.input(0).shape;
  s->batch = x[0];
  s->channels = x[1];
  s->plane = graph::numel(graph::Shape(x.begin() + 2, x.end()));
  s->num_tasks = ctx.node().attr_int("num_tasks", 0);
  s->hidden = ctx.input(6).shape[0];
  s->embedding = ctx.input(6).shape[1];
  s->epsilon = ctx.node().attr_float("epsilon", 1e-5f);
  s->momentum = ctx.node().attr_float("momentum", 0.1f);
  for (size_t i = 2; i < 10; ++i) ctx.require(ctx.input(i).is_constant(), "input " + std::to_string(i) + " must be a constant");
  s->trained_mean = constant_floats(ctx, 2);
  s->trained_var = constant_floats(ctx, 3);
  s->route_w1 = constant_floats(ctx, 6);
  s->route_b1 = constant_floats(ctx, 7);
  s->route_w2 = constant_floats(ctx, 8);
  s->route_b2 = constant_floats(ctx, 9);
  const size_t table = static_cast<size_t>(s->num_tasks * s->channels);
  s->running_mean.assign(s->trained_mean, s->trained_mean + table);
  s->running_var.assign(s->trained_var, s->trained_var + table);
  s->routed_gamma.resize(static_cast<size_t>(s->channels));
  s->routed_beta.resize(static_cast<size_t>(s->channels));
  s->hidden_units.resize(static_cast<size_t>(s->hidden));
  return s;
}

// [gamma; beta] = route_w2 @ relu(route_w1 @ e + route_b1) + route_b2
void route_embedding(DabnState& s, std::span<const float> e) {
  for (int64_t j = 0; j < s.hidden; ++j) {
    double sum = s.route_b1[j];
    for (int64_t i = 0; i < s.embedding; ++i) sum += double(s.route_w1[j * s.embedding + i]) * e[i];
    s.hidden_units[j] = std::max(sum, 0.0);
  }
  for (int64_t o = 0; o < 2 * s.channels; ++o) {
    double sum = s.route_b2[o];
    for (int64_t j = 0; j < s.hidden; ++j) sum += double(s.route_w2[o * s.hidden + j]) * s.hidden_units[j];
    (o < s.channels ? s.routed_gamma[o] : s.routed_beta[o - s.channels]) = static_cast<float>(sum);
  }
}

// The biased mean and variance of channel c over every (n, i), in double.
std::pair<double, double> batch_statistics(const DabnState& s, const float* x, int64_t c) {
  const auto count = static_cast<double>(s.values_per_channel());
  double sum = 0;
  for (int64_t n = 0; n < s.batch; ++n) {
    const float* row = x + (n * s.channels + c) * s.plane;
    for (int64_t i = 0; i < s.plane; ++i) sum += row[i];
  }
  const double mean = sum / count;
  double squares = 0;
  for (int64_t n = 0; n < s.batch; ++n) {
    const float* row = x + (n * s.channels + c) * s.plane;
    for (int64_t i = 0; i < s.plane; ++i) squares += (row[i] - mean) * (row[i] - mean);
  }
  return {mean, squares / count};
}

void run_dabn(const RunContext& ctx) {
  DabnState& s = ctx.mutable_state_as<DabnState>();
  const float* x = ctx.inputs[0].as<const float>();
  const int64_t task = ctx.inputs[1].as<const int64_t>()[0];
  float* y = ctx.outputs[0].as<float>();
  if (task < 0 || task >= s.num_tasks) {
    std::fill(y, y + ctx.outputs[0].numel, std::numeric_limits<float>::quiet_NaN());
    return;
  }
  const float* gamma = s.use_routed ? s.routed_gamma.data() : ctx.inputs[4].as<const float>() + task * s.channels;
  const float* beta = s.use_routed ? s.routed_beta.data() : ctx.inputs[5].as<const float>() + task * s.channels;
  float* running_mean = s.running_mean.data() + task * s.channels;
  float* running_var = s.running_var.data() + task * s.channels;
  const double keep = 1.0 - double(s.momentum);
  const auto count = static_cast<double>(s.values_per_channel());

  for (int64_t c = 0; c < s.channels; ++c) {
    double mean = running_mean[c], var = running_var[c];
    if (s.adapt) {
      std::tie(mean, var) = batch_statistics(s, x, c);
      running_mean[c] = static_cast<float>(keep * running_mean[c] + s.momentum * mean);
      running_var[c] = static_cast<float>(keep * running_var[c] + s.momentum * var * count / (count - 1));
    }
    const auto shift = static_cast<float>(mean);
    const auto gain = static_cast<float>(gamma[c] / std::sqrt(var + s.epsilon));
    for (int64_t n = 0; n < s.batch; ++n) {
      const int64_t base = (n * s.channels + c) * s.plane;
      for (int64_t i = 0; i < s.plane; ++i) y[base + i] = (x[base + i] - shift) * gain + beta[c];
    }
  }
}

void control_dabn(KernelState& state, const ControlCommand& command) {
  auto& s = static_cast<DabnState&>(state);
  if (const auto* c = std::get_if<SetTaskEmbedding>(&command)) {
    if (c->embedding.empty()) {
      s.use_routed = false;
      return;
    }
    check(static_cast<int64_t>(c->embedding.size()) == s.embedding,
          "the task embedding has " + std::to_string(c->embedding.size()) + " values; the DABN routing MLP takes " +
              std::to_string(s.embedding));
    route_embedding(s, c->embedding);
    s.use_routed = true;
  } else if (const auto* c = std::get_if<SetAdaptation>(&command)) {
    check(!c->adapt || s.values_per_channel() >= 2,
          "adapt mode needs at least 2 values per channel for batch statistics, the DABN input has " +
              std::to_string(s.values_per_channel()));
    s.adapt = c->adapt;
  } else if (std::holds_alternative<ResetState>(command)) {
    std::copy(s.trained_mean, s.trained_mean + s.running_mean.size(), s.running_mean.begin());
    std::copy(s.trained_var, s.trained_var + s.running_var.size(), s.running_var.begin());
  } else if (const auto* c = std::get_if<SaveState>(&command)) {
    c->out->insert(c->out->end(), s.running_mean.begin(), s.running_mean.end());
    c->out->insert(c->out->end(), s.running_var.begin(), s.running_var.end());
  } else if (const auto* c = std::get_if<LoadState>(&command)) {
    const size_t table = s.running_mean.size();
    check(c->in.size() == 2 * table, "a DABN state has " + std::to_string(2 * table) + " values, got " +
                                         std::to_string(c->in.size()));
    std::copy(c->in.begin(), c->in.begin() + table, s.running_mean.begin());
    std::copy(c->in.begin() + table, c->in.end(), s.running_var.begin());
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(dabn_ref,
                     {.op = "DABN", .name = "ref", .prepare = prepare_dabn, .run = run_dabn, .control = control_dabn});

}  // namespace omni::kernels
