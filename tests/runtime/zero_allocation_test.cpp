// After the first run(), run() makes no heap allocation: every allocation function of the
// process is counted while run() executes.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "omni/graph/graph.h"
#include "omni/omni.h"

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
// operator new goes through malloc in libstdc++, but count it directly too.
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

namespace omni {
namespace {

graph::Graph model() {
  graph::Graph g;
  graph::ValueId v = g.add_input("x", DType::kFloat32, {3, 1000});
  for (int i = 0; i < 4; ++i) {
    const graph::ValueId out = g.add_value("t" + std::to_string(i), DType::kFloat32, {});
    g.add_node("Relu", {v}, {out});
    v = out;
  }
  g.outputs = {v};
  return g;
}

long allocations_during_second_run(int threads) {
  SessionOptions o;
  o.threads = threads;
  Session s = Session::from_graph(model(), o);
  s.run();
  allocations = 0;
  counting = true;
  s.run();
  counting = false;
  return allocations.load();
}

TEST(ZeroAllocation, HookCountsAllocations) {
  counting = true;
  void* p = std::malloc(16);
  std::string* s = new std::string(100, 'x');
  counting = false;
  std::free(p);
  delete s;
  EXPECT_GE(allocations.load(), 2);
}

TEST(ZeroAllocation, RunAllocatesNothingAfterTheFirstRun) {
  EXPECT_EQ(allocations_during_second_run(1), 0);
  EXPECT_EQ(allocations_during_second_run(2), 0);
}

}  // namespace
}  // namespace omni
