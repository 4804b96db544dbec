// Weights stored as bfloat16 (graph::TensorData::stored_as_bf16, what omni-convert --precision
// bf16 writes): the bf16 kernels of Gemm, MatMul and Conv pack them straight from their bits.
// Through the real session, on every ISA of this CPU:
//   - bf16 kernels (x86): outputs bitwise those of the same weights stored as float32 (the
//     float32 values of those bfloat16s), and the float32 copy is never made;
//   - float32 and reference kernels: the copy is made (once, by the first reader), and the
//     outputs are again bitwise those of the float32 weights.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "omni/kernels/half.h"
#include "omni/kernels/precision.h"
#include "optimized_test_util.h"

namespace omni::testing {
namespace {

using kernels::BFloat16;
using kernels::Precision;

// Values rounded to bfloat16, as float32.
std::vector<float> bf16_values(size_t n, uint32_t seed) {
  std::vector<float> v = random_floats(n, seed);
  for (float& x : v) x = BFloat16::from_float(x).to_float();
  return v;
}

graph::TensorData stored_as_bf16(const graph::TensorData& floats) {
  const size_t count = floats.size() / sizeof(float);
  std::vector<uint16_t> halves(count);
  for (size_t i = 0; i < count; ++i) {
    uint32_t bits = 0;
    std::memcpy(&bits, floats.data() + i * sizeof bits, sizeof bits);
    EXPECT_EQ(bits & 0xffffu, 0u) << "element " << i << " is not a bfloat16 value";
    halves[i] = static_cast<uint16_t>(bits >> 16);
  }
  return graph::TensorData::bf16_copy_of(halves);
}

struct Outcome {
  std::vector<uint8_t> output;
  std::string kernel;
  int stored = 0, widened = 0;  // of the weights stored as bfloat16: how many, how many widened
};

// Runs the node of `c` with its weights (the constant inputs bf16 kernels round:
// kernels::bf16_kernels_round_input) stored as float32 or, with `bf16_weights`, as bfloat16.
Outcome run(const NodeCase& c, bool bf16_weights, const SessionOptions& options) {
  graph::Graph g = c.make().build();
  const graph::Node& node = g.nodes.at(0);
  std::vector<graph::TensorData> stored;
  for (size_t i = 0; i < node.inputs.size(); ++i) {
    if (!node.has_input(i)) continue;
    graph::Value& v = g.values[static_cast<size_t>(node.inputs[i])];
    if (!bf16_weights || !v.is_constant() || !kernels::bf16_kernels_round_input(node.op, i)) continue;
    v.constant = stored_as_bf16(*v.constant);
    stored.push_back(*v.constant);  // shares the widening with the session's copy
  }
  Session session = Session::from_graph(std::move(g), options);
  size_t fed = 0;
  for (const NodeCase::Input& in : c.inputs) {
    if (!in.tensor || in.constant) continue;
    std::memcpy(session.input(fed++).data(), in.tensor->bytes.data(), in.tensor->bytes.size());
  }
  session.run();
  Outcome out;
  const TensorView y = session.output(0);
  out.output.assign(static_cast<const uint8_t*>(y.data()), static_cast<const uint8_t*>(y.data()) + y.bytes());
  out.kernel = session.steps().at(0).kernel;
  out.stored = static_cast<int>(stored.size());
  for (const graph::TensorData& t : stored) out.widened += t.widened() ? 1 : 0;
  return out;
}

#if defined(__x86_64__)
constexpr bool kBf16Kernels = true;
#else
constexpr bool kBf16Kernels = false;
#endif

void expect_packed_from_bf16(const NodeCase& c, int weights) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string("isa ") + std::string(kernels::isa_name(isa)));
    // bf16 kernels are x86's: elsewhere a bf16 session runs the float32 ones (checked below).
    for (int threads : {1, 2}) {
      if (!kBf16Kernels) break;
      const Outcome floats = run(c, false, fastest(threads, Precision::kBf16));
      const Outcome halves = run(c, true, fastest(threads, Precision::kBf16));
      EXPECT_NE(halves.kernel.find("bf16"), std::string::npos) << "chose " << halves.kernel;
      EXPECT_EQ(halves.kernel, floats.kernel);
      EXPECT_EQ(halves.stored, weights);
      EXPECT_EQ(halves.widened, 0) << halves.kernel << " made a float32 copy of a bfloat16 weight";
      EXPECT_EQ(halves.output, floats.output) << halves.kernel << ", " << threads << " threads";
    }
    const Outcome floats = run(c, false, fastest(1));
    const Outcome halves = run(c, true, fastest(1));
    EXPECT_EQ(halves.kernel.find("bf16"), std::string::npos) << "chose " << halves.kernel;
    EXPECT_EQ(halves.widened, weights) << halves.kernel << " read a bfloat16 weight without its float32 copy";
    EXPECT_EQ(halves.output, floats.output) << halves.kernel;
  }
  const Outcome floats = run(c, false, OpTest::reference_options());
  const Outcome halves = run(c, true, OpTest::reference_options());
  EXPECT_EQ(halves.widened, weights);
  EXPECT_EQ(halves.output, floats.output) << "reference kernels";
}

// An operand of `shape`: a constant of bfloat16 values (a weight) or a runtime input.
void add_operand(NodeCase& c, const Shape& shape, bool constant, uint32_t seed) {
  const auto n = static_cast<size_t>(graph::numel(shape));
  constant ? c.constant(Tensor::f32(shape, bf16_values(n, seed))) : c.input(Tensor::f32(shape, random_floats(n, seed)));
}

TEST(Bf16StoredWeights, GemmPacksBothOperandsFromTheirBits) {
  struct GemmCase {
    const char* what;
    Shape a;
    bool a_constant;
    Shape b;
    bool b_constant;
    const char* transpose;  // or nullptr
    bool bias;
  };
  const GemmCase cases[] = {
      {"Linear: A [5, 37] x B^T [40, 37] + bias, K odd", {5, 37}, false, {40, 37}, true, "transB", true},
      {"constant A^T [33, 6] x runtime B [33, 19]", {33, 6}, true, {33, 19}, false, "transA", false},
      {"both constant", {9, 16}, true, {16, 70}, true, nullptr, false},
  };
  uint32_t seed = 1;
  for (const GemmCase& g : cases) {
    SCOPED_TRACE(g.what);
    NodeCase c{.op = "Gemm"};
    add_operand(c, g.a, g.a_constant, seed++);
    add_operand(c, g.b, g.b_constant, seed++);
    const int64_t n = g.transpose && std::string(g.transpose) == "transB" ? g.b[0] : g.b[1];
    if (g.bias) c.constant(Tensor::f32({n}, random_floats(static_cast<size_t>(n), seed++)));  // float32: added
    if (g.transpose) c.attr(g.transpose, int64_t{1});
    expect_packed_from_bf16(c, (g.a_constant ? 1 : 0) + (g.b_constant ? 1 : 0));
  }
}

TEST(Bf16StoredWeights, MatMulPacksEachBatchOfBFromItsBits) {
  NodeCase c{.op = "MatMul"};
  c.input(Tensor::f32({2, 7, 33}, random_floats(2 * 7 * 33, 8)));
  c.constant(Tensor::f32({2, 33, 65}, bf16_values(2 * 33 * 65, 9)));
  expect_packed_from_bf16(c, 1);
}

TEST(Bf16StoredWeights, ConvPacksItsFiltersFromTheirBits) {
  struct Shape4 {
    int64_t c, h, w, m, k, stride;
  };
  // 1x1; a stride-2 3x3 over a 16 x 15 map (filters as GEMM rows); a 3x3 over a 7 x 7 map
  // (pixels as rows: the filters packed transposed); K = 65 * 9 = 585, odd.
  for (const Shape4& p : {Shape4{24, 6, 5, 64, 1, 1}, Shape4{5, 16, 15, 64, 3, 2}, Shape4{65, 7, 7, 128, 3, 1}}) {
    SCOPED_TRACE("C " + std::to_string(p.c) + " map " + std::to_string(p.h) + "x" + std::to_string(p.w) + " filters " +
                 std::to_string(p.m) + " kernel " + std::to_string(p.k) + " stride " + std::to_string(p.stride));
    NodeCase c{.op = "Conv"};
    c.input(Tensor::f32({1, p.c, p.h, p.w}, random_floats(static_cast<size_t>(p.c * p.h * p.w), 10)));
    c.constant(Tensor::f32({p.m, p.c, p.k, p.k}, bf16_values(static_cast<size_t>(p.m * p.c * p.k * p.k), 11)));
    c.constant(Tensor::f32({p.m}, random_floats(static_cast<size_t>(p.m), 12)));
    const int64_t pad = p.k / 2;
    c.attr("strides", std::vector<int64_t>{p.stride, p.stride}).attr("pads", std::vector<int64_t>{pad, pad, pad, pad});
    expect_packed_from_bf16(c, 1);
  }
}

}  // namespace
}  // namespace omni::testing
