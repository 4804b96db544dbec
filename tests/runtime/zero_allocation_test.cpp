// After the first run(), run() makes no heap allocation: every allocation function of the
// process is counted while run() executes.
#include <gtest/gtest.h>

#include "allocation_counter.h"

#include <cstdlib>

#include "omni/graph/graph.h"
#include "omni/omni.h"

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
  return testing::count_allocations([&] { s.run(); });
}

TEST(ZeroAllocation, HookCountsAllocations) {
  void* p = nullptr;
  std::string* s = nullptr;
  EXPECT_GE(testing::count_allocations([&] {
              p = std::malloc(16);
              s = new std::string(100, 'x');
            }),
            2);
  std::free(p);
  delete s;
}

TEST(ZeroAllocation, RunAllocatesNothingAfterTheFirstRun) {
  EXPECT_EQ(allocations_during_second_run(1), 0);
  EXPECT_EQ(allocations_during_second_run(2), 0);
}

}  // namespace
}  // namespace omni
