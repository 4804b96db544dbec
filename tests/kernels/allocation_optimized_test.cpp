// The optimized kernels make no heap allocation in run() after the first run, on every ISA
// of this CPU and for 1 and 2 threads: a small network of every kind of optimized node is run
// while every allocation function of the process is counted (the hook of
// tests/runtime/zero_allocation_test.cpp).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "omni/graph/graph.h"
#include "optimized_test_util.h"

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
extern "C" void* __libc_memalign(size_t, size_t);

namespace {
std::atomic<bool> counting{false};
std::atomic<long> allocations{0};
void note() {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  note();
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* aligned_alloc(size_t a, size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  note();
  *out = __libc_memalign(a, n);
  return *out ? 0 : ENOMEM;
}
}
void* operator new(size_t n) {
  note();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace omni::testing {
namespace {

graph::ValueId weights(graph::Graph& g, const std::string& name, Shape shape, uint32_t seed) {
  const std::vector<float> v = random_floats(static_cast<size_t>(graph::numel(shape)), seed);
  return g.add_constant(name, shape, std::span<const float>(v));
}

// x [1, 3, 20, 20] -> 3x3/2 conv+relu (im2col) -> 1x1 conv with residual (1x1) -> reshape to
// [8, 100] -> MatMul by a constant [100, 24] -> Gemm (transB) with bias -> MatMul by itself^T.
graph::Graph network() {
  graph::Graph g;
  const graph::ValueId x = g.add_input("x", DType::kFloat32, {1, 3, 20, 20});
  const graph::ValueId c1 = g.add_value("c1", DType::kFloat32, {});
  g.add_node("FusedConv", {x, weights(g, "w1", {8, 3, 3, 3}, 1), weights(g, "b1", {8}, 2)}, {c1},
             {{"strides", std::vector<int64_t>{2, 2}}, {"pads", std::vector<int64_t>{1, 1, 1, 1}}, {"activation", std::string("Relu")}});
  const graph::ValueId c2 = g.add_value("c2", DType::kFloat32, {});
  g.add_node("FusedConv", {c1, weights(g, "w2", {8, 8, 1, 1}, 3), graph::kNoValue, c1}, {c2}, {});
  const graph::ValueId flat = g.add_value("flat", DType::kFloat32, {});
  const std::vector<int64_t> shape = {8, 100};
  g.add_node("Reshape", {c2, g.add_constant("shape", {2}, std::span<const int64_t>(shape))}, {flat});
  const graph::ValueId m1 = g.add_value("m1", DType::kFloat32, {});
  g.add_node("MatMul", {flat, weights(g, "w3", {100, 24}, 4)}, {m1});
  const graph::ValueId m2 = g.add_value("m2", DType::kFloat32, {});
  g.add_node("Gemm", {m1, weights(g, "w4", {16, 24}, 5), weights(g, "b4", {16}, 6)}, {m2}, {{"transB", int64_t{1}}});
  const graph::ValueId m2t = g.add_value("m2t", DType::kFloat32, {});
  g.add_node("Transpose", {m2}, {m2t});
  const graph::ValueId out = g.add_value("out", DType::kFloat32, {});
  g.add_node("MatMul", {m2, m2t}, {out});
  g.outputs = {out};
  return g;
}

long allocations_during_second_run(int threads) {
  Session s = Session::from_graph(network(), fastest(threads));
  for (const StepInfo& step : s.steps()) {
    if (step.node.find("Reshape") == std::string::npos && step.node.find("Transpose") == std::string::npos) {
      EXPECT_NE(step.kernel, "ref") << step.node;
    }
  }
  s.run();
  allocations = 0;
  counting = true;
  s.run();
  counting = false;
  return allocations.load();
}

TEST(OptimizedKernelsAllocation, HookCountsAllocations) {
  counting = true;
  void* p = std::malloc(16);
  counting = false;
  std::free(p);
  EXPECT_GE(allocations.load(), 1);
}

TEST(OptimizedKernelsAllocation, RunAllocatesNothingAfterTheFirstRun) {
  for (Isa isa : optimized_isas()) {
    ScopedIsaCap cap(isa);
    SCOPED_TRACE(std::string(kernels::isa_name(isa)));
    EXPECT_EQ(allocations_during_second_run(1), 0);
    EXPECT_EQ(allocations_during_second_run(2), 0);
  }
}

}  // namespace
}  // namespace omni::testing
