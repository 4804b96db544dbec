#include "omni/kernels/balanced_share.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace omni::kernels {
namespace {

// Every task goes to exactly one thread, in contiguous runs in thread order.
void expect_partition(const std::vector<double>& costs, int threads) {
  int64_t next = 0;
  for (int t = 0; t < threads; ++t) {
    const auto [begin, end] = balanced_share(static_cast<int64_t>(costs.size()), t, threads,
                                             [&](int64_t i) { return costs[static_cast<size_t>(i)]; });
    ASSERT_LE(begin, end);
    ASSERT_EQ(begin, next) << "thread " << t << " of " << threads;
    next = end;
  }
  EXPECT_EQ(next, static_cast<int64_t>(costs.size()));
}

TEST(BalancedShare, PartitionsRandomCostsForAnyThreadCount) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> costs(rng() % 40);
    for (double& c : costs) c = rng() % 4 == 0 ? 0.0 : static_cast<double>(rng() % 100);
    for (int threads = 1; threads <= 5; ++threads) expect_partition(costs, threads);
  }
}

TEST(BalancedShare, CutsByCostNotByCount) {
  // 6 full panels and one with 4 tiles of 32: a count split gives thread 1 the light panel
  // and thread 0 a whole panel more work; a cost split cuts at the middle of the work.
  std::vector<double> costs(7, 32.0);
  costs[6] = 4.0;
  auto share = [&](int t) { return balanced_share(7, t, 2, [&](int64_t i) { return costs[static_cast<size_t>(i)]; }); };
  EXPECT_EQ(share(0), (std::pair<int64_t, int64_t>{0, 3}));
  EXPECT_EQ(share(1), (std::pair<int64_t, int64_t>{3, 7}));
  // Equal costs: halves.
  auto equal = [](int64_t n, int t) { return balanced_share(n, t, 2, [](int64_t) { return 1.0; }); };
  EXPECT_EQ(equal(8, 0), (std::pair<int64_t, int64_t>{0, 4}));
  EXPECT_EQ(equal(8, 1), (std::pair<int64_t, int64_t>{4, 8}));
}

TEST(BalancedShare, OneThreadOrNoCostTakesEverythingOnThreadZero) {
  EXPECT_EQ(balanced_share(5, 0, 1, [](int64_t) { return 1.0; }), (std::pair<int64_t, int64_t>{0, 5}));
  EXPECT_EQ(balanced_share(5, 0, 2, [](int64_t) { return 0.0; }), (std::pair<int64_t, int64_t>{0, 5}));
  EXPECT_EQ(balanced_share(5, 1, 2, [](int64_t) { return 0.0; }), (std::pair<int64_t, int64_t>{5, 5}));
  EXPECT_EQ(balanced_share(0, 1, 2, [](int64_t) { return 1.0; }), (std::pair<int64_t, int64_t>{0, 0}));
}

}  // namespace
}  // namespace omni::kernels
