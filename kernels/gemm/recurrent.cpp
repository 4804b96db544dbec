// LSTM and GRU on packed SGEMM (graph/ops/recurrent.cpp has the contract, the reference
// kernel kernels/reference/recurrent.cpp the definition). Per direction: one GEMM gives
// every time step's input projection at once, X [rows, input] * W^T + the biases that add
// to it; then each step is one GEMM of the hidden state, h [batch, hidden] * R^T (LSTM: with
// that step's projection as its residual), and the gates in float. GRU adds the projection
// gate by gate, since its h gate takes the recurrent term through the reset gate; with
// linear_before_reset = 0 it multiplies (r . h) by the h gate's rows of R in a second GEMM
// per step. W, R, B and P are constants, packed at load. Taken when they are constants and
// there is no sequence_lens (every row then runs the whole sequence); otherwise the
// reference runs.
// Every sum is a fixed chain of FMAs whatever the thread count (gemm/sgemm.h), and the gates
// are computed in one order: results are the same bits at any number of threads.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "omni/kernels/cpu_features.h"
#include "omni/kernels/recurrent_params.h"
#include "omni/kernels/registry.h"
#include "sgemm.h"

namespace omni::kernels {
namespace {

using gemm::MatrixView;
using gemm::SgemmPlan;

struct Direction {
  gemm::AlignedFloats w_packed, r_packed, r_h_packed;  // W^T, R^T (GRU lbr 0: z, r rows), R_h^T
  std::vector<float> x_bias;  // [G * H]: Wb + Rb (GRU: Rb only for z and r)
  std::vector<float> r_h_bias;  // GRU [H]: Rb of the h gate
  std::vector<float> peephole;  // LSTM [3 * H] (i, o, f), zeros without P
};

struct RecurrentGemmState : KernelState {
  RecurrentParams p;
  SgemmPlan x_plan;   // [seq * batch, input] x [input, G * H]
  SgemmPlan h_plan;   // [batch, H] x [H, recurrent columns]
  SgemmPlan rh_plan;  // GRU lbr 0: [batch, H] x [H, H]
  int64_t recurrent_columns = 0;  // of h_plan: G * H, or 2 * H for GRU lbr 0
  std::vector<Direction> direction;
  size_t pack_floats = 0;  // scratch for packing A
};

template <Isa kIsa> bool supports_recurrent(const PrepareContext& ctx) {
  if (ctx.isa() != kIsa || !gemm::sgemm_microkernel(kIsa)) return false;
  if (ctx.has_input(4)) return false;  // sequence_lens: the reference
  for (size_t i : {1, 2, 3, 7}) {
    if (ctx.has_input(i) && !ctx.input(i).is_constant()) return false;
  }
  return true;
}

template <Isa kIsa> std::unique_ptr<KernelState> prepare_recurrent(const PrepareContext& ctx) {
  auto s = std::make_unique<RecurrentGemmState>();
  s->p = recurrent_params(ctx);
  const RecurrentParams& rp = s->p;
  const int64_t H = rp.hidden, G = rp.gates, GH = G * H;
  const bool split_h = !rp.lstm && !rp.linear_before_reset;
  s->recurrent_columns = split_h ? 2 * H : GH;
  s->x_plan = SgemmPlan(gemm::sgemm_microkernel(kIsa, rp.seq * rp.batch), rp.seq * rp.batch, GH, rp.input);
  s->h_plan = SgemmPlan(gemm::sgemm_microkernel(kIsa, rp.batch), rp.batch, s->recurrent_columns, H);
  if (split_h) s->rh_plan = SgemmPlan(gemm::sgemm_microkernel(kIsa, rp.batch), rp.batch, H, H);

  const float* w = ctx.input(1).constant->as<float>();
  const float* r = ctx.input(2).constant->as<float>();
  const float* b = ctx.has_input(3) ? ctx.input(3).constant->as<float>() : nullptr;
  const float* p = rp.lstm && ctx.has_input(7) ? ctx.input(7).constant->as<float>() : nullptr;
  for (int64_t d = 0; d < rp.dirs; ++d) {
    Direction& dir = s->direction.emplace_back();
    // B[k][n] = W[n][k]: W^T as strides.
    dir.w_packed = gemm::AlignedFloats(s->x_plan.packed_b_floats());
    s->x_plan.pack_b({w + d * GH * rp.input, 1, rp.input}, dir.w_packed.data());
    dir.r_packed = gemm::AlignedFloats(s->h_plan.packed_b_floats());
    s->h_plan.pack_b({r + d * GH * H, 1, H}, dir.r_packed.data());
    if (split_h) {
      dir.r_h_packed = gemm::AlignedFloats(s->rh_plan.packed_b_floats());
      s->rh_plan.pack_b({r + d * GH * H + 2 * H * H, 1, H}, dir.r_h_packed.data());
    }
    dir.x_bias.assign(static_cast<size_t>(GH), 0.0f);
    dir.r_h_bias.assign(static_cast<size_t>(H), 0.0f);
    for (int64_t q = 0; b && q < GH; ++q) {
      const float wb = b[d * 2 * GH + q], rb = b[d * 2 * GH + GH + q];
      const bool h_gate_of_gru = !rp.lstm && q >= 2 * H;
      dir.x_bias[static_cast<size_t>(q)] = h_gate_of_gru ? wb : wb + rb;
      if (h_gate_of_gru) dir.r_h_bias[static_cast<size_t>(q - 2 * H)] = rb;
    }
    dir.peephole.assign(static_cast<size_t>(3 * H), 0.0f);
    if (p) std::copy(p + d * 3 * H, p + (d + 1) * 3 * H, dir.peephole.begin());
  }
  s->pack_floats = std::max({s->x_plan.packed_a_floats(), s->h_plan.packed_a_floats(),
                             split_h ? s->rh_plan.packed_a_floats() : size_t{0}});
  // Scratch: the projections [seq * batch, G * H], the step's gates [batch, G * H], h, c,
  // r . h and its product with R_h [batch, H] each, then the packing buffer.
  const size_t floats = static_cast<size_t>(rp.seq * rp.batch * GH + rp.batch * GH + 4 * rp.batch * H);
  s->scratch_bytes = (floats + 16 + s->pack_floats) * sizeof(float);
  return s;
}

float sigmoid(float v) { return 1.0f / (1.0f + std::exp(-v)); }

void run_recurrent(const RunContext& ctx) {
  const auto& state = ctx.state_as<RecurrentGemmState>();
  const RecurrentParams& s = state.p;
  const int64_t H = s.hidden, GH = s.gates * H, B = s.batch;
  const float* x = ctx.inputs[0].as<const float>();
  const float* h0 = ctx.inputs.size() > 5 ? static_cast<const float*>(ctx.inputs[5].data) : nullptr;
  const float* c0 = s.lstm && ctx.inputs.size() > 6 ? static_cast<const float*>(ctx.inputs[6].data) : nullptr;
  float* y = ctx.outputs[0].as<float>();
  float* y_h = ctx.outputs.size() > 1 ? ctx.outputs[1].as<float>() : nullptr;
  float* y_c = ctx.outputs.size() > 2 ? ctx.outputs[2].as<float>() : nullptr;
  float* projected = static_cast<float*>(ctx.scratch);
  float* gates = projected + s.seq * B * GH;
  float* h = gates + B * GH;
  float* c = h + B * H;
  float* reset_h = c + B * H;
  float* reset_term = reset_h + B * H;
  // The packing buffer, 64-byte aligned after the rest.
  const auto base = reinterpret_cast<std::uintptr_t>(reset_term + B * H);
  float* pack = reinterpret_cast<float*>((base + 63) / 64 * 64);
  const auto clipped = [&](float v) { return s.clip > 0 ? std::clamp(v, -s.clip, s.clip) : v; };

  for (int64_t d = 0; d < s.dirs; ++d) {
    const Direction& dir = state.direction[static_cast<size_t>(d)];
    gemm::SgemmEpilogue bias;
    bias.col_shift = dir.x_bias.data();
    gemm::sgemm(state.x_plan, {x, s.input, 1}, nullptr, {}, dir.w_packed.data(), projected, GH, bias, pack, ctx.threads);
    for (int64_t b = 0; b < B; ++b) {
      for (int64_t j = 0; j < H; ++j) {
        h[b * H + j] = h0 ? h0[s.state_at(d, b) + j] : 0.0f;
        c[b * H + j] = c0 ? c0[s.state_at(d, b) + j] : 0.0f;
      }
    }
    const bool backwards = s.backwards(d);
    for (int64_t step = 0; step < s.seq; ++step) {
      const int64_t t = backwards ? s.seq - 1 - step : step;
      // gates = h R^T (LSTM: + this step's projection, rows t of every batch row).
      gemm::SgemmEpilogue add_projection;
      if (s.lstm) {
        add_projection.residual = projected + s.x_row(t, 0) * GH;
        add_projection.ld_residual = (s.layout == 0 ? 1 : s.seq) * GH;  // batch rows apart in the projections
      }
      gemm::sgemm(state.h_plan, {h, H, 1}, nullptr, {}, dir.r_packed.data(), gates, GH,
                  add_projection, pack, ctx.threads);
      if (s.lstm) {  // gates i, o, f, c; peepholes i, o, f
        for (int64_t b = 0; b < B; ++b) {
          const float* g = gates + b * GH;
          for (int64_t j = 0; j < H; ++j) {
            float& cj = c[b * H + j];
            const float i = sigmoid(clipped(g[j] + dir.peephole[j] * cj));
            const float f = sigmoid(clipped(g[2 * H + j] + dir.peephole[2 * H + j] * cj));
            const float candidate = std::tanh(clipped(g[3 * H + j]));
            cj = f * cj + i * candidate;
            const float o = sigmoid(clipped(g[H + j] + dir.peephole[H + j] * cj));
            h[b * H + j] = o * std::tanh(cj);
          }
        }
      } else {  // gates z, r, h
        if (!s.linear_before_reset) {
          for (int64_t b = 0; b < B; ++b) {
            const float* xp = projected + s.x_row(t, b) * GH;
            for (int64_t j = 0; j < H; ++j) {
              reset_h[b * H + j] = sigmoid(clipped(gates[b * GH + H + j] + xp[H + j])) * h[b * H + j];
            }
          }
          // The h gate's recurrent term (r . h) R_h^T + Rb_h, after the reset gate.
          gemm::SgemmEpilogue r_bias;
          r_bias.col_shift = dir.r_h_bias.data();
          gemm::sgemm(state.rh_plan, {reset_h, H, 1}, nullptr, {}, dir.r_h_packed.data(), reset_term, H, r_bias, pack,
                      ctx.threads);
        }
        for (int64_t b = 0; b < B; ++b) {
          const float* g = gates + b * GH;
          const float* xp = projected + s.x_row(t, b) * GH;
          for (int64_t j = 0; j < H; ++j) {
            const float r_j = sigmoid(clipped(g[H + j] + xp[H + j]));
            const float recurrent = s.linear_before_reset ? r_j * (g[2 * H + j] + dir.r_h_bias[j]) : reset_term[b * H + j];
            const float candidate = std::tanh(clipped(xp[2 * H + j] + recurrent));
            const float z = sigmoid(clipped(g[j] + xp[j]));
            h[b * H + j] = (1 - z) * candidate + z * h[b * H + j];
          }
        }
      }
      for (int64_t b = 0; b < B; ++b) std::memcpy(y + s.y_at(t, d, b), h + b * H, static_cast<size_t>(H) * sizeof(float));
    }
    for (int64_t b = 0; b < B; ++b) {
      if (y_h) std::memcpy(y_h + s.state_at(d, b), h + b * H, static_cast<size_t>(H) * sizeof(float));
      if (y_c) std::memcpy(y_c + s.state_at(d, b), c + b * H, static_cast<size_t>(H) * sizeof(float));
    }
  }
}

constexpr int kGemmPriority = 10;

#define OMNI_RECURRENT_KERNELS(suffix, isa)                                                 \
  OMNI_REGISTER_KERNEL(lstm_gemm_##suffix, {.op = "LSTM",                                    \
                                            .name = "lstm_f32_sgemm_" #suffix,               \
                                            .priority = kGemmPriority,                       \
                                            .prepare = prepare_recurrent<isa>,               \
                                            .run = run_recurrent,                            \
                                            .supports = supports_recurrent<isa>});           \
  OMNI_REGISTER_KERNEL(gru_gemm_##suffix, {.op = "GRU",                                      \
                                           .name = "gru_f32_sgemm_" #suffix,                 \
                                           .priority = kGemmPriority,                        \
                                           .prepare = prepare_recurrent<isa>,                \
                                           .run = run_recurrent,                             \
                                           .supports = supports_recurrent<isa>})

#if defined(__x86_64__)
OMNI_RECURRENT_KERNELS(avx2, Isa::kAvx2);
OMNI_RECURRENT_KERNELS(avx512, Isa::kAvx512);
#endif
#if defined(__aarch64__)
OMNI_RECURRENT_KERNELS(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels
