// The committed golden vectors (tests/golden/omniadapt_tiny, both variants) through the
// converter library and the runtime, with the reference kernels and with the fastest ones:
// two tasks, an unseen embedding, three adapt-mode runs and a frozen run after them; and the
// fastest kernels at 1, 2, 3 and 4 threads, every output bitwise the same.
#include <gtest/gtest.h>

#include <cstring>

#include "policy_parity.h"

namespace omni::parity {
namespace {

struct Case {
  const char* variant;
  KernelChoice kernels;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.variant << (c.kernels == KernelChoice::kReference ? " reference" : " fastest");
}

class GoldenParity : public ::testing::TestWithParam<Case> {};

TEST_P(GoldenParity, MatchesPyTorch) {
  PolicyOptions options;
  options.session.kernels = GetParam().kernels;
  const PolicyReport report = check_policy(OMNI_GOLDEN_DIR, GetParam().variant, options);
  EXPECT_EQ(report.dabn_layers, 20u);  // every BatchNorm of ResNet18 is one DABN step
  EXPECT_EQ(report.task_names, (std::vector<std::string>{"task_a", "task_b"}));
  // 2 tasks x (actions, spatial attention), unseen, 3 adapt runs, after adapt, after reset.
  ASSERT_EQ(report.comparisons.size(), 10u);
  for (const Comparison& c : report.comparisons) {
    EXPECT_TRUE(c.passed()) << describe(c);
    std::printf("  %s %s\n", GetParam().variant, describe(c).c_str());
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, GoldenParity,
                         ::testing::Values(Case{"act", KernelChoice::kReference}, Case{"hit", KernelChoice::kReference},
                                           Case{"act", KernelChoice::kFastest}, Case{"hit", KernelChoice::kFastest}),
                         [](const auto& info) {
                           return std::string(info.param.variant) +
                                  (info.param.kernels == KernelChoice::kReference ? "_reference" : "_fastest");
                         });

TEST(GoldenParityThreads, EveryOutputIsBitwiseTheSameAtOneToFourThreads) {
  for (const char* variant : {"act", "hit"}) {
    PolicyOptions options;
    options.session.kernels = KernelChoice::kFastest;
    options.session.threads = 1;
    const PolicyReport one = check_policy(OMNI_GOLDEN_DIR, variant, options);
    for (int threads = 2; threads <= 4; ++threads) {
      options.session.threads = threads;
      const PolicyReport many = check_policy(OMNI_GOLDEN_DIR, variant, options);
      ASSERT_EQ(many.comparisons.size(), one.comparisons.size());
      for (size_t i = 0; i < one.comparisons.size(); ++i) {
        const std::vector<float>& a = one.comparisons[i].ours;
        const std::vector<float>& b = many.comparisons[i].ours;
        ASSERT_FALSE(a.empty()) << describe(one.comparisons[i]);
        ASSERT_EQ(a.size(), b.size());
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0)
            << variant << " " << one.comparisons[i].name << ": 1 and " << threads << " threads differ";
      }
    }
  }
}

}  // namespace
}  // namespace omni::parity
