// Reference LSTM and GRU: every batch row of every direction stepped through its sequence
// one time step at a time, each gate's pre-activation a double-precision sum over X's and
// the previous hidden state's terms (graph/ops/recurrent.cpp has the contract and gate order).
#include <algorithm>
#include <cmath>
#include <cstring>

#include "omni/kernels/index_util.h"
#include "omni/kernels/recurrent_params.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct RecurrentState : KernelState {
  RecurrentParams p;
  std::vector<int64_t> lengths;  // per batch row
};

std::unique_ptr<KernelState> prepare_recurrent(const PrepareContext& ctx) {
  auto s = std::make_unique<RecurrentState>();
  s->p = recurrent_params(ctx);
  const RecurrentParams& p = s->p;
  s->lengths = ctx.has_input(4) ? constant_ints(ctx, 4) : std::vector<int64_t>(static_cast<size_t>(p.batch), p.seq);
  // h, c, the gates' pre-activations and GRU's r (.) h, as doubles.
  s->scratch_bytes = static_cast<size_t>(3 * p.hidden + p.gates * p.hidden) * sizeof(double);
  return s;
}

double sigmoid(double v) { return 1.0 / (1.0 + std::exp(-v)); }

const float* data(const RunContext& ctx, size_t i) {
  return i < ctx.inputs.size() ? static_cast<const float*>(ctx.inputs[i].data) : nullptr;
}

void run_recurrent(const RunContext& ctx) {
  const RecurrentState& state = ctx.state_as<RecurrentState>();
  const RecurrentParams& s = state.p;
  const float* x = data(ctx, 0);
  const float* w = data(ctx, 1);
  const float* r = data(ctx, 2);
  const float* bias = data(ctx, 3);
  const float* h0 = data(ctx, 5);
  const float* c0 = s.lstm ? data(ctx, 6) : nullptr;
  const float* p = s.lstm ? data(ctx, 7) : nullptr;
  float* y = static_cast<float*>(ctx.outputs[0].data);
  float* y_h = ctx.outputs.size() > 1 ? static_cast<float*>(ctx.outputs[1].data) : nullptr;
  float* y_c = ctx.outputs.size() > 2 ? static_cast<float*>(ctx.outputs[2].data) : nullptr;
  const int64_t H = s.hidden, G = s.gates;
  double* h = static_cast<double*>(ctx.scratch);
  double* c = h + H;
  double* rh = c + H;
  double* pre = rh + H;
  const auto clipped = [&](double v) { return s.clip > 0 ? std::clamp<double>(v, -s.clip, s.clip) : v; };
  // Row `row` of `m` ([G * H, n] for direction d) dotted with v (n values).
  const auto dot = [](const float* row, const double* v, int64_t n) {
    double sum = 0;
    for (int64_t k = 0; k < n; ++k) sum += static_cast<double>(row[k]) * v[k];
    return sum;
  };
  std::memset(y, 0, ctx.outputs[0].numel * sizeof(float));  // steps past a row's length stay 0

  for (int64_t d = 0; d < s.dirs; ++d) {
    const bool backwards = s.backwards(d);
    const float* wd = w + d * G * H * s.input;
    const float* rd = r + d * G * H * H;
    for (int64_t b = 0; b < s.batch; ++b) {
      for (int64_t j = 0; j < H; ++j) {
        h[j] = h0 ? h0[s.state_at(d, b) + j] : 0.0;
        c[j] = c0 ? c0[s.state_at(d, b) + j] : 0.0;
      }
      const int64_t len = state.lengths[static_cast<size_t>(b)];
      for (int64_t step = 0; step < len; ++step) {
        const int64_t t = backwards ? len - 1 - step : step;
        const float* xt = x + s.x_row(t, b) * s.input;
        for (int64_t q = 0; q < G * H; ++q) {
          double v = 0;
          const float* wrow = wd + q * s.input;
          for (int64_t k = 0; k < s.input; ++k) v += static_cast<double>(wrow[k]) * xt[k];
          // GRU's h gate adds its recurrent term and bias below, around the reset gate.
          const bool recurrent_here = s.lstm || q < 2 * H;
          if (bias) v += bias[d * 2 * G * H + q] + (recurrent_here ? double{bias[d * 2 * G * H + G * H + q]} : 0.0);
          if (recurrent_here) v += dot(rd + q * H, h, H);
          pre[q] = v;
        }
        if (s.lstm) {  // gates i, o, f, c; peepholes i, o, f
          for (int64_t j = 0; j < H; ++j) {
            const double pi = p ? p[d * 3 * H + j] : 0.0, po = p ? p[d * 3 * H + H + j] : 0.0,
                         pf = p ? p[d * 3 * H + 2 * H + j] : 0.0;
            const double i = sigmoid(clipped(pre[j] + pi * c[j]));
            const double f = sigmoid(clipped(pre[2 * H + j] + pf * c[j]));
            const double g = std::tanh(clipped(pre[3 * H + j]));
            c[j] = f * c[j] + i * g;
            const double o = sigmoid(clipped(pre[H + j] + po * c[j]));
            rh[j] = o * std::tanh(c[j]);  // the new h, kept apart until every j has its old one
          }
        } else {  // gates z, r, h
          const float* rh_rows = rd + 2 * H * H;
          double* reset_h = rh + 0;  // r (.) h first, then the new h
          for (int64_t j = 0; j < H; ++j) reset_h[j] = sigmoid(clipped(pre[H + j])) * h[j];
          for (int64_t j = 0; j < H; ++j) {
            const double r_j = sigmoid(clipped(pre[H + j]));
            const double rbh = bias ? bias[d * 2 * G * H + G * H + 2 * H + j] : 0.0;
            const double recurrent = s.linear_before_reset ? r_j * (dot(rh_rows + j * H, h, H) + rbh)
                                                           : dot(rh_rows + j * H, reset_h, H) + rbh;
            const double candidate = std::tanh(clipped(pre[2 * H + j] + recurrent));
            const double z = sigmoid(clipped(pre[j]));
            pre[j] = (1 - z) * candidate + z * h[j];  // z is used up: the new h takes its place
          }
          std::copy(pre, pre + H, rh);
        }
        for (int64_t j = 0; j < H; ++j) {
          h[j] = rh[j];
          y[s.y_at(t, d, b) + j] = static_cast<float>(h[j]);
        }
      }
      for (int64_t j = 0; j < H; ++j) {
        if (y_h) y_h[s.state_at(d, b) + j] = static_cast<float>(h[j]);
        if (y_c) y_c[s.state_at(d, b) + j] = static_cast<float>(c[j]);
      }
    }
  }
}

}  // namespace

OMNI_REGISTER_KERNEL(lstm_ref, {.op = "LSTM", .name = "ref", .prepare = prepare_recurrent, .run = run_recurrent});
OMNI_REGISTER_KERNEL(gru_ref, {.op = "GRU", .name = "ref", .prepare = prepare_recurrent, .run = run_recurrent});

}  // namespace omni::kernels
