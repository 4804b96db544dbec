// parallel_for (omni/kernels/parallel_for.h): every task runs exactly once, its writes are
// visible when the call returns, two tasks running at once never share a slot, and calls
// from inside a task or from several threads at once complete. Plain (non-atomic) writes
// where the kernels make them, so ThreadSanitizer checks the call's synchronization.
#include "omni/kernels/parallel_for.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace omni::kernels {
namespace {

const int kThreadCounts[] = {1, 2, 3, 4, 7};
const int64_t kCounts[] = {0, 1, 2, 3, 5, 8, 17, 64, 1000, 100003};

TEST(ParallelFor, RunsEveryTaskExactlyOnce) {
  for (int threads : kThreadCounts) {
    for (int64_t count : kCounts) {
      std::vector<int> runs(static_cast<size_t>(count), 0);
      parallel_for(threads, count, [&](int64_t i) { ++runs[static_cast<size_t>(i)]; });
      for (int64_t i = 0; i < count; ++i) {
        ASSERT_EQ(runs[static_cast<size_t>(i)], 1) << "task " << i << " of " << count << ", threads " << threads;
      }
    }
  }
}

TEST(ParallelFor, BalancedRunsEveryTaskExactlyOnce) {
  for (int threads : kThreadCounts) {
    for (int64_t count : kCounts) {
      std::vector<int> runs(static_cast<size_t>(count), 0);
      // Uneven costs, and a zero-cost tail (runners with no share of their own).
      auto cost = [&](int64_t i) { return i < count / 2 ? static_cast<double>(i % 7 + 1) : 0.0; };
      parallel_for_balanced(threads, count, cost, [&](int64_t i) { ++runs[static_cast<size_t>(i)]; });
      for (int64_t i = 0; i < count; ++i) {
        ASSERT_EQ(runs[static_cast<size_t>(i)], 1) << "task " << i << " of " << count << ", threads " << threads;
      }
    }
  }
}

TEST(ParallelFor, TasksRunningAtOnceHaveDifferentSlots) {
  for (int threads : kThreadCounts) {
    std::vector<std::atomic<int>> in_use(static_cast<size_t>(threads));
    std::atomic<int> clashes{0}, out_of_range{0};
    parallel_for(threads, 4000, [&](int64_t i, int slot) {
      if (slot < 0 || slot >= threads) {
        ++out_of_range;
        return;
      }
      if (in_use[static_cast<size_t>(slot)].exchange(1) != 0) ++clashes;
      volatile int64_t spin = 0;
      for (int64_t k = 0; k < 200 + i % 5 * 100; ++k) spin = spin + k;
      in_use[static_cast<size_t>(slot)].store(0);
    });
    EXPECT_EQ(clashes.load(), 0) << "threads " << threads;
    EXPECT_EQ(out_of_range.load(), 0) << "threads " << threads;
  }
}

TEST(ParallelFor, ACallFromInsideATaskRunsItsTasks) {
  std::vector<int> runs(64 * 32, 0);
  parallel_for(2, 64,
               [&](int64_t i) { parallel_for(2, 32, [&](int64_t j) { ++runs[static_cast<size_t>(i * 32 + j)]; }); });
  for (size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i], 1) << "task " << i;
}

TEST(ParallelFor, CallsFromSeveralThreadsAtOnceAllComplete) {
  constexpr int kCallers = 3, kCalls = 200;
  constexpr int64_t kCount = 97;
  std::vector<std::vector<int>> sums(kCallers, std::vector<int>(kCount, 0));
  std::vector<std::thread> callers;
  for (int c = 0; c < kCallers; ++c) {
    callers.emplace_back([&, c] {
      for (int call = 0; call < kCalls; ++call) {
        parallel_for(2, kCount, [&](int64_t i) { ++sums[static_cast<size_t>(c)][static_cast<size_t>(i)]; });
      }
    });
  }
  for (auto& t : callers) t.join();
  for (int c = 0; c < kCallers; ++c) {
    for (int64_t i = 0; i < kCount; ++i) ASSERT_EQ(sums[static_cast<size_t>(c)][static_cast<size_t>(i)], kCalls);
  }
}

TEST(ParallelFor, MoreThreadsThanCoresAndBackComplete) {
  // The pool grows to 15 workers here; the calls at 2 threads after it pass the others over.
  for (int threads : {16, 2, 5, 2}) {
    std::vector<int> runs(5000, 0);
    for (int call = 0; call < 20; ++call)
      parallel_for(threads, 5000, [&](int64_t i) { ++runs[static_cast<size_t>(i)]; });
    for (size_t i = 0; i < runs.size(); ++i) ASSERT_EQ(runs[i], 20) << "task " << i << ", threads " << threads;
  }
}

}  // namespace
}  // namespace omni::kernels
