#include "memory_planner.h"

#include <gtest/gtest.h>

#include <random>

namespace omni::runtime {
namespace {

bool overlaps(const BufferRequest& a, size_t oa, const BufferRequest& b, size_t ob) {
  const bool in_time = a.first_step <= b.last_step && b.first_step <= a.last_step;
  const bool in_space = oa < ob + b.bytes && ob < oa + a.bytes;
  return in_time && in_space && a.bytes && b.bytes;
}

TEST(MemoryPlanner, ReusesMemoryAlongAChain) {
  // A chain of 8 buffers of 1000 bytes, each alive for its producer and its consumer.
  std::vector<BufferRequest> r;
  for (size_t i = 0; i < 8; ++i) r.push_back({1000, i, i + 1});
  const MemoryPlan p = plan_memory(r);
  EXPECT_EQ(p.arena_bytes, 2 * 1024u);  // two live at a time, each rounded up to 64
  for (size_t i = 0; i + 1 < r.size(); ++i) EXPECT_NE(p.offsets[i], p.offsets[i + 1]);
}

TEST(MemoryPlanner, AlignsEveryOffset) {
  std::vector<BufferRequest> r = {{3, 0, 5}, {65, 0, 5}, {1, 0, 5}, {130, 2, 3}};
  const MemoryPlan p = plan_memory(r, 64);
  for (size_t off : p.offsets) EXPECT_EQ(off % 64, 0u);
}

TEST(MemoryPlanner, NeverOverlapsLiveBuffersOnRandomPlans) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<BufferRequest> r(1 + rng() % 40);
    size_t total = 0;
    for (auto& b : r) {
      b.bytes = rng() % 5 == 0 ? 0 : 1 + rng() % 5000;
      b.first_step = rng() % 30;
      b.last_step = b.first_step + rng() % 10;
      total += (b.bytes + 63) / 64 * 64;
    }
    const MemoryPlan p = plan_memory(r);
    EXPECT_LE(p.arena_bytes, total);
    for (size_t i = 0; i < r.size(); ++i) {
      EXPECT_LE(p.offsets[i] + r[i].bytes, p.arena_bytes);
      for (size_t j = i + 1; j < r.size(); ++j) {
        ASSERT_FALSE(overlaps(r[i], p.offsets[i], r[j], p.offsets[j])) << "trial " << trial << ": " << i << " and " << j;
      }
    }
  }
}

TEST(MemoryPlanner, IsDeterministic) {
  std::vector<BufferRequest> r = {{100, 0, 2}, {100, 1, 3}, {50, 2, 4}, {100, 3, 5}};
  EXPECT_EQ(plan_memory(r).offsets, plan_memory(r).offsets);
}

}  // namespace
}  // namespace omni::runtime
