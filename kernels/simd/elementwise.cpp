// SIMD elementwise kernels over the rows of simd/elementwise.h: Add, Sub, Mul, Div, AddRelu
// (float32, any numpy broadcast) and Relu, Sigmoid, Exp (float32). The output is cut into
// rows (see RowLayout: a same-shape op is one row, a per-channel [C, 1, 1] operand gives rows
// of H * W against one value, a [D] bias rows of D against the whole bias), and rows into
// chunks of kChunk: independent tasks, so the thread count changes no result.
// Declined (the reference takes them): other dtypes.
#include "simd/elementwise.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "omni/kernels/broadcast.h"
#include "omni/kernels/parallel_for.h"
#include "omni/kernels/registry.h"

namespace omni::kernels::simd {

#if defined(__x86_64__)
extern const ElementwiseOps elementwise_avx2, elementwise_avx512;
#elif defined(__aarch64__)
extern const ElementwiseOps elementwise_neon;
#endif

const ElementwiseOps* elementwise_ops(Isa isa) {
  switch (isa) {
#if defined(__x86_64__)
    case Isa::kAvx2:
      return &elementwise_avx2;
    case Isa::kAvx512:
      return &elementwise_avx512;
#elif defined(__aarch64__)
    case Isa::kNeon:
      return &elementwise_neon;
#endif
    default:
      return nullptr;
  }
}

namespace {

constexpr int64_t kChunk = 8192;       // elements per task at most
constexpr int64_t kSmallWork = 32768;  // one thread below this many elements

// The output as `rows` rows of `length`: the longest run of trailing dims along which each
// operand is either whole (a row of it) or broadcast (one value per row); the leading dims
// then say, through each operand's strides, where its row r starts.
struct RowLayout {
  int64_t rows = 1, length = 1;
  Operands operands = Operands::kRows;
  std::vector<int64_t> dims, a_strides, b_strides;  // the leading dims, outermost first

  std::pair<int64_t, int64_t> offsets(int64_t r) const {
    int64_t a = 0, b = 0;
    for (size_t d = dims.size(); d-- > 0;) {
      const int64_t coordinate = r % dims[d];
      r /= dims[d];
      a += coordinate * a_strides[d];
      b += coordinate * b_strides[d];
    }
    return {a, b};
  }
};

RowLayout row_layout(const graph::Shape& a, const graph::Shape& b, const graph::Shape& y) {
  const std::vector<int64_t> sa = broadcast_strides(a, y), sb = broadcast_strides(b, y);
  // Dims of size 1 change no index: leave them out.
  std::vector<size_t> kept;
  for (size_t d = 0; d < y.size(); ++d) {
    if (y[d] > 1) kept.push_back(d);
  }
  RowLayout l;
  size_t inner = kept.size();  // kept[inner..] are the row's dims
  if (!kept.empty()) {
    const size_t last = kept.back();
    const bool a_broadcast = sa[last] == 0, b_broadcast = sb[last] == 0;  // not both: y[last] > 1
    while (inner > 0 && (sa[kept[inner - 1]] == 0) == a_broadcast && (sb[kept[inner - 1]] == 0) == b_broadcast) {
      l.length *= y[kept[--inner]];
    }
    l.operands = a_broadcast ? Operands::kScalarRow : b_broadcast ? Operands::kRowScalar : Operands::kRows;
  }
  for (size_t k = 0; k < inner; ++k) {
    l.dims.push_back(y[kept[k]]);
    l.a_strides.push_back(sa[kept[k]]);
    l.b_strides.push_back(sb[kept[k]]);
    l.rows *= y[kept[k]];
  }
  if (graph::numel(y) == 0) l.rows = l.length = 0;
  return l;
}

struct SimdElementwiseState : KernelState {
  RowLayout layout;
  BinaryRowFn binary = nullptr;
  UnaryRowFn unary = nullptr;
};

// Calls row(r, start, n) for every chunk [start, start + n) of every row, over the threads.
template <class Row>
void for_each_chunk(const RowLayout& l, int threads, Row&& row) {
  const int64_t chunks = l.length == 0 ? 0 : (l.length + kChunk - 1) / kChunk;
  const int team = l.rows * l.length < kSmallWork ? 1 : threads;
  parallel_for(team, l.rows * chunks, [&](int64_t t) {
    const int64_t r = t / chunks, start = t % chunks * kChunk;
    row(r, start, std::min(kChunk, l.length - start));
  });
}

bool all_float(const PrepareContext& ctx) {
  for (size_t i = 0; i < ctx.num_inputs(); ++i) {
    if (ctx.input(i).dtype != DType::kFloat32) return false;
  }
  return true;
}

template <Isa kIsa, BinaryOp kOp>
bool supports_binary(const PrepareContext& ctx) {
  return ctx.isa() == kIsa && elementwise_ops(kIsa) && all_float(ctx);
}

template <Isa kIsa, BinaryOp kOp>
std::unique_ptr<KernelState> prepare_binary(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdElementwiseState>();
  s->layout = row_layout(ctx.input(0).shape, ctx.input(1).shape, ctx.output(0).shape);
  s->binary = elementwise_ops(kIsa)->binary[static_cast<int>(kOp)][static_cast<int>(s->layout.operands)];
  return s;
}

void run_binary(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdElementwiseState>();
  const RowLayout& l = s.layout;
  const float* a = ctx.inputs[0].as<const float>();
  const float* b = ctx.inputs[1].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  const bool a_row = l.operands != Operands::kScalarRow, b_row = l.operands != Operands::kRowScalar;
  for_each_chunk(l, ctx.threads, [&](int64_t r, int64_t start, int64_t n) {
    const auto [a_offset, b_offset] = l.offsets(r);
    s.binary(a + a_offset + (a_row ? start : 0), b + b_offset + (b_row ? start : 0), y + r * l.length + start, n);
  });
}

template <Isa kIsa, UnaryOp kOp>
bool supports_unary(const PrepareContext& ctx) {
  return ctx.isa() == kIsa && elementwise_ops(kIsa) && all_float(ctx);
}

template <Isa kIsa, UnaryOp kOp>
std::unique_ptr<KernelState> prepare_unary(const PrepareContext& ctx) {
  auto s = std::make_unique<SimdElementwiseState>();
  s->layout.length = graph::numel(ctx.output(0).shape);
  s->unary = elementwise_ops(kIsa)->unary[static_cast<int>(kOp)];
  return s;
}

void run_unary(const RunContext& ctx) {
  const auto& s = ctx.state_as<SimdElementwiseState>();
  const float* x = ctx.inputs[0].as<const float>();
  float* y = ctx.outputs[0].as<float>();
  for_each_chunk(s.layout, ctx.threads, [&](int64_t, int64_t start, int64_t n) { s.unary(x + start, y + start, n); });
}

constexpr int kSimdPriority = 10;

#define OMNI_SIMD_ELEMENTWISE_KERNEL(id, op_type, kind, op_enum, suffix, isa)        \
  OMNI_REGISTER_KERNEL(id##_simd_##suffix, {.op = op_type,                           \
                                            .name = "elementwise_f32_simd_" #suffix, \
                                            .priority = kSimdPriority,               \
                                            .prepare = prepare_##kind<isa, op_enum>, \
                                            .run = run_##kind,                       \
                                            .supports = supports_##kind<isa, op_enum>})
#define OMNI_SIMD_ELEMENTWISE_KERNELS(suffix, isa)                                            \
  OMNI_SIMD_ELEMENTWISE_KERNEL(add, "Add", binary, BinaryOp::kAdd, suffix, isa);              \
  OMNI_SIMD_ELEMENTWISE_KERNEL(sub, "Sub", binary, BinaryOp::kSub, suffix, isa);              \
  OMNI_SIMD_ELEMENTWISE_KERNEL(mul, "Mul", binary, BinaryOp::kMul, suffix, isa);              \
  OMNI_SIMD_ELEMENTWISE_KERNEL(div, "Div", binary, BinaryOp::kDiv, suffix, isa);              \
  OMNI_SIMD_ELEMENTWISE_KERNEL(add_relu, "AddRelu", binary, BinaryOp::kAddRelu, suffix, isa); \
  OMNI_SIMD_ELEMENTWISE_KERNEL(relu, "Relu", unary, UnaryOp::kRelu, suffix, isa);             \
  OMNI_SIMD_ELEMENTWISE_KERNEL(sigmoid, "Sigmoid", unary, UnaryOp::kSigmoid, suffix, isa);    \
  OMNI_SIMD_ELEMENTWISE_KERNEL(exp, "Exp", unary, UnaryOp::kExp, suffix, isa)

#if defined(__x86_64__)
OMNI_SIMD_ELEMENTWISE_KERNELS(avx2, Isa::kAvx2);
OMNI_SIMD_ELEMENTWISE_KERNELS(avx512, Isa::kAvx512);
#elif defined(__aarch64__)
OMNI_SIMD_ELEMENTWISE_KERNELS(neon, Isa::kNeon);
#endif

}  // namespace
}  // namespace omni::kernels::simd
