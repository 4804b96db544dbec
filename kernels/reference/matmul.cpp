// Reference MatMul: for each (batch, row) of the output, Y[m, :] = sum over k of A[m, k] * B[k, :],
// k ascending, in float. Threads split the output rows, so each element's summation order and
// hence the result are the same for any thread count. Batch offsets are computed in prepare().
#include <algorithm>

#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"

namespace omni::kernels {
namespace {

struct MatMulState : KernelState {
  int64_t m = 1, k = 1, n = 1;
  // Per output batch: where its A and B matrices start (broadcast batch dims repeat them).
  std::vector<int64_t> a_offset, b_offset;
};

// Element strides of `batch` (right-aligned into `out_batch`), 0 along broadcast dims.
std::vector<int64_t> broadcast_batch_strides(const graph::Shape& batch, const graph::Shape& out_batch, int64_t matrix) {
  std::vector<int64_t> strides(out_batch.size(), 0);
  int64_t stride = matrix;
  for (size_t i = batch.size(); i-- > 0;) {
    if (batch[i] != 1) strides[i + out_batch.size() - batch.size()] = stride;
    stride *= batch[i];
  }
  return strides;
}

std::unique_ptr<KernelState> prepare_matmul(const PrepareContext& ctx) {
  auto s = std::make_unique<MatMulState>();
  const graph::Shape& a = ctx.input(0).shape;
  const graph::Shape& b = ctx.input(1).shape;
  const size_t a_matrix_rank = std::min<size_t>(2, a.size());
  const size_t b_matrix_rank = std::min<size_t>(2, b.size());
  s->m = a.size() >= 2 ? a[a.size() - 2] : 1;
  s->k = a.back();
  s->n = b.size() >= 2 ? b.back() : 1;
  const graph::Shape batch_a(a.begin(), a.end() - static_cast<std::ptrdiff_t>(a_matrix_rank));
  const graph::Shape batch_b(b.begin(), b.end() - static_cast<std::ptrdiff_t>(b_matrix_rank));
  const graph::Shape batch = graph::broadcast_shapes(batch_a, batch_b);
  const std::vector<int64_t> a_strides = broadcast_batch_strides(batch_a, batch, s->m * s->k);
  const std::vector<int64_t> b_strides = broadcast_batch_strides(batch_b, batch, s->k * s->n);
  const int64_t batches = graph::numel(batch);
  std::vector<int64_t> index(batch.size(), 0);
  for (int64_t i = 0; i < batches; ++i) {
    int64_t a_off = 0, b_off = 0;
    for (size_t d = 0; d < batch.size(); ++d) {
      a_off += index[d] * a_strides[d];
      b_off += index[d] * b_strides[d];
    }
    s->a_offset.push_back(a_off);
    s->b_offset.push_back(b_off);
    for (size_t d = batch.size(); d-- > 0;) {  // next batch index, last dim fastest
      if (++index[d] < batch[d]) break;
      index[d] = 0;
    }
  }
  return s;
}

void run_matmul(const RunContext& ctx) {
  const auto& s = ctx.state_as<MatMulState>();
  const float* a = ctx.inputs[0].as<const float>();
  const float* b = ctx.inputs[1].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const int64_t rows = static_cast<int64_t>(s.a_offset.size()) * s.m;

  parallel_for(ctx.threads, rows, [&](int64_t r) {
    const int64_t batch = r / s.m;
    const float* a_row = a + s.a_offset[batch] + (r % s.m) * s.k;
    const float* b_matrix = b + s.b_offset[batch];
    float* y_row = y + r * s.n;
    std::fill(y_row, y_row + s.n, 0.0f);
    for (int64_t k = 0; k < s.k; ++k) {
      const float a_mk = a_row[k];
      const float* b_row = b_matrix + k * s.n;
      for (int64_t n = 0; n < s.n; ++n) y_row[n] += a_mk * b_row[n];
    }
  });
}

}  // namespace

OMNI_REGISTER_KERNEL(matmul_ref, {.op = "MatMul", .name = "ref", .prepare = prepare_matmul, .run = run_matmul});

}  // namespace omni::kernels
