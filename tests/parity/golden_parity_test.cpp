// The committed golden vectors (tests/golden/omniadapt_tiny, both variants) through the
// converter library and the runtime, with the reference kernels and with the fastest ones:
// two tasks, an unseen embedding, three adapt-mode runs and a frozen run after them.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace omni::parity
